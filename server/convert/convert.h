#pragma once
// All proto ↔ core conversion of the server, and the only place where units change: the API
// speaks mm, deg, mm/s, deg/s (unit in every field name), core speaks SI. FromProto checks
// what it converts — every number finite, not denormal and within its range
// (core/common/input_ranges.h) — and names the offending field by its path in the request
// (`options.tolerance_mm must be > 0, got -1`,
// `inline_toolpath.waypoints[3].pose.position.y_mm must be within ±100000 mm, got 1e+30`);
// ToProto cannot fail.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "cellpath/v1/cell_service.pb.h"
#include "cellpath/v1/kinematics_service.pb.h"
#include "cellpath/v1/trajectory_service.pb.h"
#include "cellpath/v1/types.pb.h"
#include "core/cell/plan_job.h"
#include "core/cell/prepared_cell.h"
#include "core/toolpath/toolpath_reader.h"

namespace cellpath::server::convert {

inline constexpr double kMmPerM = 1e3;
inline constexpr double kDegPerRad = 57.295779513082320876798154814105;

// ---- requests → core ------------------------------------------------------------------

/// A position in mm → metres; InvalidArgumentError naming `field` when not finite.
absl::StatusOr<core::Vector3> FromProto(const v1::Position& position, const std::string& field);

/// A unit quaternion → rotation; InvalidArgumentError when not finite or |q| is not 1 (1e-6).
absl::StatusOr<core::Matrix3> FromProto(const v1::Quaternion& quaternion, const std::string& field);

/// A tool pose (position and orientation: quaternion or the paper's angles) → X. `gamma`
/// (optional) receives the paper's γ [rad] when the pose gave angles.
absl::StatusOr<core::Isometry3> FromProto(const v1::ToolPose& pose, const std::string& field,
                                          std::optional<double>* gamma = nullptr);

/// A pose whose frame must be `expected` (or unset, meaning `expected`).
absl::StatusOr<core::Isometry3> FromProto(const v1::Pose& pose, v1::Frame expected,
                                          const std::string& field);

/// An inline toolpath → core::Toolpath (source = its name or "inline"; frame "workpiece").
absl::StatusOr<core::Toolpath> FromProto(const v1::InlineToolpath& toolpath,
                                         const std::string& field);

/// The reader format of a toolpath file: the enum, else from file_name's extension.
absl::StatusOr<core::ToolpathFormat> FromProto(v1::ToolpathFormat format,
                                               const std::string& file_name,
                                               const std::string& field);

/// The reader options from plan options (arcs, rapids, length unit).
absl::StatusOr<core::ToolpathReadOptions> ReadOptionsFromProto(const v1::PlanOptions& options,
                                                               const std::string& field);

/// How a request's meshes are parsed: in `sandbox`'s worker processes (null: in this
/// process, which a hostile mesh can crash or hang), stopped by `interrupt` (may be null).
struct MeshParsing {
  const core::MeshSandbox* sandbox = nullptr;
  const core::Interrupt* interrupt = nullptr;
};

/// A mesh sent with a request → triangles in metres (core::LoadMeshFromMemory, parsed as
/// `parsing` says). Errors are prefixed with `field`: INVALID_ARGUMENT naming the mesh for
/// a bad or hostile mesh (also one that crashed or exhausted the parser), the interrupt's
/// DEADLINE_EXCEEDED / CANCELLED.
absl::StatusOr<core::TriangleMesh> FromProto(const v1::Mesh& mesh, const std::string& field,
                                             const MeshParsing& parsing);

/// A workpiece override (pose in the world, mesh).
absl::StatusOr<core::WorkpieceOverride> FromProto(const v1::WorkpieceOverride& workpiece,
                                                  const std::string& field,
                                                  const MeshParsing& parsing);

/// Plan options → job options. `inline_toolpath` makes an unset frame "workpiece" (an
/// inline toolpath has no file to say otherwise); files keep what their reader says.
absl::StatusOr<core::PlanJobOptions> FromProto(const v1::PlanOptions& options, bool inline_toolpath,
                                               const std::string& field,
                                               const MeshParsing& parsing);

/// Which rules the joint samples of a ValidateTrajectory stream follow: the first chunk
/// decides whether velocities and accelerations are given.
struct JointSampleLayout {
  bool decided = false;
  bool velocities = false, accelerations = false;
};

/// Appends a chunk of joint samples (deg → rad) to `trajectory` (samples and origins);
/// `first` is the index of the chunk's first sample in the whole stream. A column of the
/// wrong size names the chunk by it (`the chunk from samples[1000]:
/// sample_chunk.joint_positions_deg has 5999 values, expected 6000`), a bad value its sample
/// (`samples[1203].joint_positions_deg[2] must be finite`).
absl::Status AppendFromProto(const v1::JointSampleChunk& chunk, size_t first,
                             JointSampleLayout* layout, core::JointTrajectory* trajectory);

// ---- core → responses -----------------------------------------------------------------

void ToProto(const core::Vector3& p, v1::Position* out);  // m → mm
void ToProto(const core::Matrix3& R, v1::Quaternion* out);
void ToProto(const core::Isometry3& X, v1::Frame frame, v1::Pose* out);
void ToProto(const core::Configuration& configuration, v1::Configuration* out);
/// The API's name of an IK family: kOpw → SOLVER_KIND_ANALYTIC (its historical name),
/// kThreeParallel → SOLVER_KIND_THREE_PARALLEL, kNumeric → SOLVER_KIND_NUMERIC.
v1::SolverKind ToProto(core::IkFamily family);
void ToProto(const core::Event& event, const core::RobotModel& robot, v1::Event* out);
void ToProto(const core::ValidationSummary& summary, const core::PreparedCell& cell,
             const std::vector<std::pair<std::string, std::string>>& unchecked_pairs,
             v1::ValidationSummary* out);
void ToProto(const core::TrajectorySummary& summary, const core::RobotModel& robot,
             v1::TrajectorySummary* out);
void ToProto(const core::PlanNote& note, v1::PlanNote* out);
/// Planned samples [first, first + samples.size()) as one chunk (its fields replaced; their
/// capacity is kept, so a reused chunk allocates nothing).
/// With them the chunk's waypoint positions and finished corners (PlanJobSink::OnSamples).
void ToProto(size_t first, std::span<const core::JointSample> samples,
             std::span<const core::Vector3> waypoint_positions,
             std::span<const core::CornerSummary> corners, v1::SampleChunk* out);
void ToProto(const core::CornerSummary& corner, v1::CornerSummary* out);
/// The robot's chain joints with their limits and the cell's margins.
void ToProto(const core::PreparedCell& cell, google::protobuf::RepeatedPtrField<v1::Joint>* out);
/// The whole cell (GetCell).
void ToProto(const core::PreparedCell& cell, const std::string& cell_id, v1::Cell* out);
/// The header of a PlanToolpath stream.
void ToProto(const core::PreparedCell& cell, const std::string& cell_id,
             const core::Toolpath& toolpath, const core::PlanOutline& outline,
             const core::PlanJobSummary& summary, v1::PlanHeader* out);
/// The last message of a PlanToolpath stream.
void ToProto(const core::PreparedCell& cell, const core::PlanJobSummary& summary, int event_count,
             v1::PlanSummary* out);
/// One IK answer.
void ToProto(const core::TcpSolution& solution, v1::IkSolution* out);

}  // namespace cellpath::server::convert
