#pragma once
/// What a cell says of itself in cell.yaml, read without loading the cell: its name and
/// description, for listings of many cells (a server's ListCells) that must stay cheap and
/// must not depend on the cell's robot, meshes or scans being sound.

#include <string>

#include "absl/status/statusor.h"

namespace cellpath::core {

struct CellHeader {
  std::string name;
  std::string description;
  /// The `name` of the URDF's <robot> element, read from the file's first 64 KiB without an
  /// XML parser; empty when the URDF cannot be found or read so.
  std::string robot_name;
};

/// Reads `name` and `description` of `<directory>/cell.yaml` (at most kMaxCellFileBytes),
/// and the robot's name from the URDF it names (robot.urdf, with robot.packages).
/// @returns NotFoundError without cell.yaml; ResourceExhaustedError for a larger file;
///          InvalidArgumentError for YAML that does not parse, or a name or description that
///          is not a string (naming the line).
absl::StatusOr<CellHeader> ReadCellHeader(const std::string& directory);

}  // namespace cellpath::core
