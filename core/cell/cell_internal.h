#pragma once
// Helpers shared by cell.cc (loading) and scene_builder.cc (the collision scene).

#include <map>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/cell/cell.h"

namespace cellpath::core::internal {

// Every name an allowed pair may use → the scene bodies it stands for: each body name stands
// for itself; the bare name of a link with several <collision> elements for all of them.
std::map<std::string, std::vector<std::string>> BodyGroups(const Cell& cell);

// InvalidArgumentError naming the pair, its cell.yaml line and the unknown body when an
// allowed pair names no body of the cell (or one body twice).
absl::Status CheckAllowedCollisions(const Cell& cell);

}  // namespace cellpath::core::internal
