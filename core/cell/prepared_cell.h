#pragma once
/// A cell prepared to serve requests: the loaded Cell, its IK solver, its collision scene and
/// collision world, built once and read-only afterwards, so that many threads share one
/// PreparedCell (through std::shared_ptr<const PreparedCell>) without locks. Each request
/// brings its own scratch (planner, sampler, CollisionChecker).

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/robot/ik_solver.h"
#include "core/scene/collision_world.h"
#include "core/validate/validation.h"

namespace cellpath::core {

/// A replacement of a cell's workpiece for one request: its mesh, its placement, or both.
struct WorkpieceOverride {
  std::optional<TriangleMesh> mesh;  ///< [m], in the workpiece frame; unset: the cell's mesh
  std::optional<Isometry3> X_WP;     ///< placement in the world; unset: the cell's placement
  bool empty() const { return !mesh && !X_WP; }
};

class PreparedCell {
 public:
  /// Loads `<directory>/cell.yaml` (LoadCell), derives the IK solver, reads the meshes
  /// (BuildScene) and builds the collision world (CollisionWorld::Create), as `options` say:
  /// under options.interrupt (checked between the stages and the meshes, passed into each
  /// mesh parse and into CollisionWorld::Create), the meshes in options.sandbox (one worker
  /// for the cell), and every file read or looked for reported in options.files_read (on
  /// success the same list as files(), which also names the toolpaths).
  /// @returns the errors of LoadCell, BuildScene and CollisionWorld::Create; the interrupt's
  ///          DeadlineExceededError or CancelledError.
  static absl::StatusOr<std::unique_ptr<const PreparedCell>> Load(
      const std::string& directory, const CellLoadOptions& options = {});

  PreparedCell(const PreparedCell&) = delete;
  PreparedCell& operator=(const PreparedCell&) = delete;

  const Cell& cell() const { return cell_; }
  const IkSolver& ik() const { return *ik_; }
  const SceneDescription& scene() const { return scene_; }
  const CollisionWorld& world() const { return *world_; }
  /// Absolute paths of cell.yaml and every file it names (URDF, robot, tool, workpiece and
  /// fixture meshes, OctoMap, toolpaths), each once: a change to any of them changes the cell.
  const std::vector<std::string>& files() const { return files_; }

  /// The planning context: robot, IK solver, TCP on the flange; X_BP identity (base frame).
  PlanContext context() const;
  /// The cell's validation thresholds as ValidationOptions.
  ValidationOptions validation_options() const;
  /// The pose of the workpiece frame in the robot base frame, X_BP = X_WB⁻¹·X_WP, with X_WP
  /// from `X_WP` when set, else the cell's workpiece.
  /// @returns FailedPreconditionError when neither is there (the cell has no workpiece).
  absl::StatusOr<Isometry3> WorkpieceInBase(const std::optional<Isometry3>& X_WP) const;

  /// The robot self-pairs the collision world does not check because they touch in every
  /// sampled pose (mesh artefacts), by body name. A world made by WorldWithWorkpiece has the
  /// same ones.
  std::vector<std::pair<std::string, std::string>> UncheckedPairs() const;

  /// The collision world with the workpiece replaced (a cell without a workpiece gets one;
  /// it then needs both the mesh and the placement). Builds the workpiece's tree only: every
  /// other body shares the cell world's (CollisionWorld::Create's `reuse`), and the robot's
  /// always-touching self-pairs are taken from the cell's world, which keeps reporting them.
  /// @returns FailedPreconditionError for a placement without a mesh on a cell without a workpiece
  /// (or a mesh without a placement), or CollisionWorld::Create's errors.
  absl::StatusOr<std::unique_ptr<CollisionWorld>> WorldWithWorkpiece(
      const WorkpieceOverride& workpiece) const;

 private:
  PreparedCell() = default;

  Cell cell_;
  std::unique_ptr<IkSolver> ik_;
  SceneDescription scene_;
  std::unique_ptr<CollisionWorld> world_;
  std::vector<std::string> files_;
};

/// Where a TCP pose of an IK request is given.
enum class TcpFrame { kBase, kWorkpiece };

/// One IK answer for a TCP pose: the joints and how they relate to the cell's limits.
struct TcpSolution {
  IkSolution solution;
  bool within_limits = true;   ///< inside the URDF position limits (SolveAll returns only such)
  bool within_margins = true;  ///< also outside the cell's position margins (warning zone)
};

/// Every IK solution of the TCP pose X (in `frame`; the workpiece frame at `X_WP`, else the
/// cell's workpiece): X_BF = X_BP·X·X_FT⁻¹, then InverseKinematics::SolveAll. No solution is
/// an empty list, not an error.
/// @returns InvalidArgumentError for a non-finite pose, FailedPreconditionError for the
///          workpiece frame on a cell without a workpiece.
absl::StatusOr<std::vector<TcpSolution>> SolveTcpPose(const PreparedCell& cell, const Isometry3& X,
                                                      TcpFrame frame,
                                                      const std::optional<Isometry3>& X_WP = {});

}  // namespace cellpath::core
