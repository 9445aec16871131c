#pragma once
/// A robot cell loaded from `<directory>/cell.yaml`: the robot (URDF) and its placement, the
/// joint limits the URDF lacks, the tool (TCP and part meshes), the workpiece, fixtures, a
/// scanned environment, allowed collisions, validation thresholds, the planner defaults and
/// the cell's toolpaths. Loaded once, read-only afterwards. Units are converted here, once:
/// mm → m, deg → rad, mesh units → m; everything in a Cell is SI.
///
/// cell.yaml (units in the key names; `?` marks optional keys):
/// ```
/// name: paper
/// description?: text
/// robot:
///   urdf: robot/kr6_r900.urdf          # relative to the cell folder, absolute, or package://
///   packages?: {cellpath_meshes: ../../meshes}   # package name → folder (relative or absolute)
///   base_link?: base_link              # default: the URDF root
///   flange_link?: tool0                # default: the leaf after the 6th revolute joint
///   placement?: {xyz_mm?: [0, 0, 0], rpy_deg?: [0, 0, 0]}   # X_WB, default identity
///   joints?:                           # per URDF joint name, each key optional (> 0, ≥ 0)
///     joint_a1: {acceleration_deg_per_s2: 1400, jerk_deg_per_s3: 14000, position_margin_deg: 2}
///   estimated_limits?: text            # the joints' accelerations and jerks are estimates: how
/// tool?:                               # absent: no tool (Tool::name empty, X_FT identity)
///   name: spindle
///   tcp: {xyz_mm?: [0, 0, 200], rpy_deg?: [180, 0, 0]}      # X_FT on the flange
///   parts?:                            # role: holder | cutter
///     - {name: holder, mesh: package://cellpath_meshes/tools/h.stl, role: holder,
///        length_unit?: m, placement?: {xyz_mm?, rpy_deg?}}   # X_FP on the flange
/// workpiece?:                          # body "workpiece", static in the world; one shape of:
///   {name: blank, mesh: workpieces/blank.stl, length_unit?: mm, placement?: {xyz_mm?, rpy_deg?}}
///   {name: blank, box: {size_mm: [x, y, z]}, placement?: ...}   # or cylinder:, sphere: as below
/// fixtures?:                           # bodies "fixture/<name>", static in the world; each
///   - {name: vise, mesh: fixtures/vise.stl, length_unit?: m, placement?: ...}  # one shape of:
///   - {name: table, box: {size_mm: [x, y, z]}, placement?: ...}       # centred at placement
///   - {name: post, cylinder: {radius_mm: r, length_mm: l}, placement?: ...}   # along z
///   - {name: ball, sphere: {radius_mm: r}, placement?: ...}
/// environment?: {octomap: scans/cell.bt, placement?: {xyz_mm?, rpy_deg?}}  # .bt or .ot; X_WO
/// allowed_collisions?: [[link_1, fixture/vise], [tool/cutter, fixture/vise]]
/// clearance_mm?: 5                     # clearance margin, ≥ 0
/// validation?: {wrist_singularity_deg?: 5, shoulder_singularity_mm?: 50,
///               elbow_singularity_deg?: 5, min_singular_value?: 0.01, position_margin_deg?: 0,
///               require_limits?: false, clearance_horizon_mm?: 0,
///               self_clearance_horizon_mm?: 0}
/// motion?: {feed_mm_per_s?, tolerance_mm?, angular_tolerance_deg?, angular_feed_deg_per_s?,
///           path_acceleration_mm_per_s2?, path_jerk_mm_per_s3?,
///           angular_acceleration_deg_per_s2?, angular_jerk_deg_per_s3?, period_s?}
/// toolpaths?: [{name: table3, file: toolpaths/table3.csv, description?: text}]
/// ```
/// rpy_deg is URDF roll-pitch-yaw, R = Rz(yaw)·Ry(pitch)·Rx(roll). length_unit is mm, m or in
/// (default m) and applies to the mesh file; given explicitly it also overrides a COLLADA
/// file's own <unit>. Tool part meshes are in the flange frame (after their placement).
/// Unset motion keys keep the MotionOptions defaults. A chain joint without
/// acceleration_deg_per_s2 or jerk_deg_per_s3 gets the RobotModelOptions default (573 deg/s^2,
/// 5730 deg/s^3) and the cell one warning (Cell::warnings) naming every such joint and the
/// values used; with validation.require_limits: true such a cell is refused instead, naming
/// the joints and the missing keys. robot.estimated_limits (a sentence saying how the values
/// were estimated) makes a warning too: the limits are given, but they are not the maker's
/// data. Body names, used by allowed_collisions and the collision scene (BuildScene):
/// robot links by link name (`<link>/<i>`, i = 0, 1, …, when a link has several <collision>
/// elements; the bare link name then stands for all of them), `tool/<part>`, `workpiece`,
/// `fixture/<name>`, and `environment` for the OctoMap. The validation values are in
/// degrees, mm, and dimensionless (min_singular_value: of J with its angular rows times 1 m),
/// all ≥ 0; a joint's position_margin_deg overrides validation.position_margin_deg. Within
/// clearance_horizon_mm (pairs with a body of the cell) and self_clearance_horizon_mm (the
/// robot's own pairs; 0: within clearance_mm only) the minimum clearance of a validation is
/// measured exactly, beyond them it is reported as a bound (ClearanceHorizons).
/// Every number is finite, not denormal, and within its range (core/common/input_ranges.h):
/// xyz_mm within ±100000, rpy_deg within ±36000, box sizes and radii and lengths in
/// [0.001, 200000] mm, the motion values in the ranges of MotionOptions, joint accelerations
/// and jerks in those of joint limits, the validation thresholds and the clearance in theirs.

#include <array>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/pose.h"
#include "core/motion/motion_options.h"
#include "core/robot/robot_model.h"
#include "core/scene/collision_world.h"
#include "core/validate/validation.h"

namespace cellpath::core {

/// What a tool part may touch: the cutter may touch the workpiece, the holder may not.
enum class ToolPartRole { kHolder, kCutter };

/// Metres per file unit of a cell's `length_unit` values.
inline constexpr double kMetre = 1.0, kMillimetre = 1e-3, kInch = 0.0254;

struct ToolPart {
  std::string name;
  std::string mesh;  ///< absolute path of the mesh file (its frame P placed on the flange)
  ToolPartRole role = ToolPartRole::kHolder;
  double length_unit = kMetre;     ///< metres per mesh file unit
  bool length_unit_given = false;  ///< declared in cell.yaml: overrides a COLLADA <unit> too
  Isometry3 X_FP = Isometry3::Identity();  ///< the mesh frame on the flange
};

struct Tool {
  std::string name;                        ///< empty: the cell has no tool
  Isometry3 X_FT = Isometry3::Identity();  ///< TCP in the flange frame; z_T = tool axis
  std::vector<ToolPart> parts;
};

/// The shape of a static body (workpiece, fixture): a mesh file or a primitive.
enum class FixtureShape { kMesh, kBox, kCylinder, kSphere };

/// The stock being machined: a mesh or a primitive (centred at its placement) in the world.
struct Workpiece {
  std::string name;  ///< empty: the cell has no workpiece
  FixtureShape shape = FixtureShape::kMesh;
  std::string mesh;  ///< kMesh: absolute path of the mesh file
  double length_unit = kMetre;
  bool length_unit_given = false;
  Vector3 size = Vector3::Zero();          ///< kBox: full side lengths [m]
  double radius = 0;                       ///< kCylinder, kSphere [m]
  double length = 0;                       ///< kCylinder, along its z axis [m]
  Isometry3 X_WP = Isometry3::Identity();  ///< the mesh (or primitive) frame in the world
};

/// A static body in the world: a mesh or a primitive centred at its placement.
struct Fixture {
  std::string name;
  FixtureShape shape = FixtureShape::kMesh;
  std::string mesh;  ///< kMesh: absolute path of the mesh file
  double length_unit = kMetre;
  bool length_unit_given = false;
  Vector3 size = Vector3::Zero();          ///< kBox: full side lengths [m]
  double radius = 0;                       ///< kCylinder, kSphere [m]
  double length = 0;                       ///< kCylinder, along its z axis [m]
  Isometry3 X_WF = Isometry3::Identity();  ///< the fixture frame in the world
};

/// The scanned environment: an OctoMap file placed in the world.
struct Environment {
  std::string octomap;  ///< absolute path of the .bt or .ot file; empty: none
  Isometry3 X_WO = Isometry3::Identity();
};

/// Two bodies (names as in BuildScene) that may touch.
struct AllowedCollision {
  std::string body_a, body_b;
  int line = 0;  ///< its line in cell.yaml (0: not from a file)
};

/// Thresholds for validating a planned trajectory, from the cell's `validation:` block and
/// `clearance_mm`, in SI.
struct ValidationSettings {
  double wrist_singularity = 5 * 0.017453292519943295;  ///< [rad] |q5| below it
  double shoulder_singularity = 0.05;                   ///< [m] wrist centre this close to axis 1
  double elbow_singularity = 5 * 0.017453292519943295;  ///< [rad] from the stretched elbow
  double min_singular_value = 0.01;  ///< of J with angular rows × 1 m (dimensionless)
  double position_margin = 0;        ///< [rad] default warning margin to a joint limit
  /// [rad] per chain joint: robot.joints.<name>.position_margin_deg, else position_margin.
  std::array<double, kDof> joint_position_margins{};
  double clearance = 0.005;  ///< [m] clearance margin between bodies
  /// [m] the minimum clearance is exact within these (ValidationOptions::clearance_horizons).
  ClearanceHorizons clearance_horizons;
  /// validation.require_limits: a chain joint without acceleration or jerk limits in
  /// robot.joints is a load error rather than a warning.
  bool require_limits = false;
};

/// The validator's options from a cell's validation settings (the same thresholds, SI).
ValidationOptions ToValidationOptions(const ValidationSettings& settings);

struct CellToolpath {
  std::string name;
  std::string file;  ///< absolute path
  std::string description;
};

struct Cell {
  std::string name;
  std::string directory;  ///< absolute path of the cell folder
  std::string description;
  std::string urdf;                        ///< absolute path of the robot's URDF file
  RobotModel robot;                        ///< dynamic limits of the cell applied
  Isometry3 X_WB = Isometry3::Identity();  ///< robot base in the world
  Tool tool;
  Workpiece workpiece;
  std::vector<Fixture> fixtures;
  Environment environment;
  std::vector<AllowedCollision> allowed_collisions;
  ValidationSettings validation;
  MotionOptions motion;  ///< the cell's planner defaults
  std::vector<CellToolpath> toolpaths;
  std::map<std::string, std::string> packages;  ///< package name → absolute folder
  /// What the user must know about the cell, one English sentence each, said wherever the
  /// cell is summarized (GetCell, the plan and validation reports): joints whose
  /// acceleration or jerk limits are defaults (one warning naming them all and the values
  /// used), limits that are estimates (robot.estimated_limits). Empty: none.
  std::vector<std::string> warnings;
};

class MeshSandbox;

/// How a cell's files are read (LoadCell, BuildScene, PreparedCell::Load).
struct CellLoadOptions {
  /// Checked between the meshes and passed into each mesh parse (a sandboxed parse is killed
  /// when it fires) and into CollisionWorld::Create; the load then returns its
  /// DeadlineExceededError or CancelledError. Null: never fires.
  const Interrupt* interrupt = nullptr;
  /// Parses the meshes in worker processes under limits (core/scene/mesh_sandbox.h), a cell's
  /// meshes in one worker; null: in this process (where a hostile mesh can crash or hang it).
  const MeshSandbox* sandbox = nullptr;
  /// Receives (appended, each path once) the absolute path of every file the load read or
  /// looked for, until it succeeded or failed: cell.yaml, the URDF, the files cell.yaml names
  /// (a missing one too) and the meshes parsed. A failed load can be kept until one of them
  /// changes. Null: not reported.
  std::vector<std::string>* files_read = nullptr;
};

/// Largest cell.yaml accepted [bytes].
inline constexpr std::size_t kMaxCellFileBytes = std::size_t{1} << 20;

/// Loads `<directory>/cell.yaml` and the robot URDF it names, and checks that every file it
/// names exists and that allowed_collisions name bodies of the cell (meshes are not read
/// here; BuildScene reads them). Messages name the file, the line and the key, e.g.
/// `cell.yaml:12: motion.feed_mm_per_s must be > 0, got 0`.
/// @returns NotFoundError for a missing folder, cell.yaml, URDF, package folder, mesh or
///          toolpath file; InvalidArgumentError for bad YAML, unknown or missing keys, wrong
///          types, non-finite, denormal or out-of-range values (naming the range), an unknown
///          length_unit, a workpiece or fixture with no or several shapes, a joint without
///          acceleration or jerk limits when validation.require_limits is set, an OctoMap that is
///          not .bt/.ot, joint or body names not in the cell, duplicate names, and the robot
///          loader's errors (with their own code) for a bad URDF; ResourceExhaustedError above
///          kMaxCellFileBytes.
absl::StatusOr<Cell> LoadCell(const std::string& directory);
/// As LoadCell, reporting the files it read or looked for in options.files_read.
absl::StatusOr<Cell> LoadCell(const std::string& directory, const CellLoadOptions& options);

/// Resolves a URI as cell files use them: `package://<name>/<path>` through Cell::packages,
/// `file:///abs/path`, an absolute path, or a path relative to Cell::directory. The file need
/// not exist.
/// @returns the absolute, normalized path; InvalidArgumentError for an empty URI, a malformed
///          package URI or another scheme; NotFoundError for an unknown package.
absl::StatusOr<std::string> ResolveUri(const Cell& cell, const std::string& uri);

/// Names of the collision bodies BuildScene makes for `cell`, in its order: robot links
/// (URDF order, links without <collision> left out), tool parts, workpiece, fixtures, and
/// "environment" when the cell has an OctoMap.
std::vector<std::string> SceneBodyNames(const Cell& cell);

/// The collision scene of a cell: robot link bodies from the URDF collision geometry (frame =
/// LinkAttachment::frame, X_FB = X_FL·X_LG; URDF meshes in metres unless COLLADA says
/// otherwise, with their <mesh scale>, package:// resolved through Cell::packages), tool
/// parts on frame 5 (X_FB = X_6F·X_FP; kind kToolHolder or kToolCutter), the workpiece and
/// fixtures on kWorldFrame, the OctoMap and its pose, the allowed pairs (a bare name of a link
/// with several bodies expands to all of them) and X_WB. Reads every mesh file.
/// @returns NotFoundError for a missing mesh file or unknown package, InvalidArgumentError
///          for a mesh LoadMesh rejects or an allowed pair naming an unknown body; messages
///          name the cell, the body and the file (and the cell.yaml line of a pair).
absl::StatusOr<SceneDescription> BuildScene(const Cell& cell);
/// As BuildScene, with the meshes read as `options` says (in one sandbox worker, under the
/// interrupt, each mesh file reported in files_read before it is read). Also the interrupt's
/// DeadlineExceededError / CancelledError, and InternalError when a sandbox worker cannot start.
absl::StatusOr<SceneDescription> BuildScene(const Cell& cell, const CellLoadOptions& options);

}  // namespace cellpath::core
