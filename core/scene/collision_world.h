#pragma once
/// Collision and clearance queries of a robot cell with FCL: robot links against each other,
/// the tool (holder, cutter), the workpiece, fixtures and a scanned environment (OctoMap).
/// A CollisionWorld is built once per cell and is read-only (shared between requests); each
/// request checks with its own CollisionChecker (pinocchio's Model/Data split). FCL stays
/// behind pimpl: no FCL type appears in this header.
///
/// Nothing slips between samples: CheckMotion bounds how far any point of a body can move
/// between two states (joint path length × the body's reach from each axis, a mimic joint's
/// axis counted with |multiplier| × its master's path length) and subdivides
/// where that bound does not clear the last distance, so a thin obstacle passed between two
/// samples is found. The same bound lets it skip exact distance queries while a pair is far.

#include <limits>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/interrupt.h"
#include "core/robot/robot_model.h"
#include "core/scene/mesh.h"

namespace cellpath::core {

/// What a body is; decides which pairs are checked.
enum class BodyKind {
  kRobotLink,   ///< a link of the robot (moves with its joint frame)
  kToolHolder,  ///< spindle, holder: may touch nothing
  kToolCutter,  ///< may touch the workpiece (that is cutting), nothing else
  kWorkpiece,
  kFixture,
  kEnvironment,  ///< the scanned environment (OctoMap)
};

/// The frame a body rides on: kWorldFrame (static), kBaseFrame (robot base), 0..5 for the
/// frame after joint 1..6, or kDof + k for the frame of the robot's mimic joint k
/// (RobotModel::LinkFrames, LinkAttachment::frame).
inline constexpr int kWorldFrame = -2;
inline constexpr int kBaseFrame = -1;

struct BodyDescription {
  std::string name;  ///< unique, e.g. "link_3", "tool/holder", "workpiece", "fixture/vise"
  BodyKind kind = BodyKind::kFixture;
  int frame = kWorldFrame;
  Isometry3 X_FB = Isometry3::Identity();  ///< pose of the body in its frame
  TriangleMesh mesh;                       ///< [m], in the body frame
};

struct SceneDescription {
  std::vector<BodyDescription> bodies;
  /// Optional OctoMap (.bt or .ot) of the scanned environment, placed in the world.
  std::string octomap_path;
  Isometry3 X_WO = Isometry3::Identity();  ///< pose of the OctoMap in the world
  /// Pairs of body names that may touch (adjacent links are allowed without listing).
  std::vector<std::pair<std::string, std::string>> allowed_pairs;
  Isometry3 X_WB = Isometry3::Identity();  ///< robot base in the world
  /// Robot self-pairs (link–link, link–tool) that touch in every one of this many seeded
  /// random configurations within the joint limits are mesh artefacts (e.g. a wrist link's
  /// mesh reaching over the next link), as MoveIt's setup assistant finds its "always in
  /// collision" pairs: they are not checked, and are listed in always_colliding_pairs().
  /// 0 turns this off.
  int always_colliding_samples = 64;
};

/// Two bodies closer than the query's margin, or touching (distance ≤ 0).
struct Contact {
  int body_a = -1, body_b = -1;  ///< indices into CollisionWorld::bodies()
  double distance = 0;           ///< [m]; 0 when in contact (FCL gives no depth for meshes)
  /// Witness points in the world frame [m]: the nearest points of body_a and body_b
  /// (distance apart); in contact, points of the contact (the same point where an OctoMap
  /// voxel penetrates a mesh), whichever query stage measured them.
  Vector3 p_a = Vector3::Zero(), p_b = Vector3::Zero();
};

struct BodyInfo {
  std::string name;
  BodyKind kind;
  int frame;
  int triangles;
};

class CollisionWorld {
 public:
  /// Builds BVH models once. Errors name the body (empty mesh, non-finite vertices) or the
  /// OctoMap file (missing, unreadable). `robot` must outlive the world.
  /// InvalidArgumentError: empty or duplicate name, frame outside {kWorldFrame, kBaseFrame,
  /// 0..robot.frame_count() − 1}, empty mesh, non-finite vertex or pose, triangle index out of
  /// range, OctoMap file that is not a .bt/.ot occupancy tree or has no occupied voxel.
  /// NotFoundError: missing OctoMap file, allowed_pairs naming an unknown body. The OctoMap becomes
  /// one kEnvironment body named "environment" on kWorldFrame (BodyInfo::triangles = occupied
  /// leaves).
  ///
  /// `reuse` (may be null): a world of the same robot whose trees may be shared. A mesh body
  /// of `scene` that equals one of `reuse` exactly (name, frame, pose, every vertex and
  /// triangle) shares its tree and bounds instead of building them, and so does the OctoMap
  /// when the file and its pose are the same: a world that differs from a cell's in one body
  /// (a request's own workpiece) costs that body's tree. Only a world of the same robot
  /// model object and robot base pose (X_WB) is reused. The trees are shared by ownership:
  /// `reuse` may be destroyed first.
  ///
  /// `interrupt` (may be null) is checked between the bodies' trees and between the sampled
  /// configurations of always_colliding_samples; once it fires, Create returns its
  /// DeadlineExceededError or CancelledError.
  static absl::StatusOr<std::unique_ptr<CollisionWorld>> Create(
      const RobotModel& robot, const SceneDescription& scene, const CollisionWorld* reuse = nullptr,
      const Interrupt* interrupt = nullptr);
  ~CollisionWorld();

  const std::vector<BodyInfo>& bodies() const;
  /// Index of the body with that name, or −1.
  int FindBody(const std::string& name) const;
  /// The pairs that are checked (kinds and allowed pairs applied), as body indices a < b.
  /// World and base count as one static frame, −1. Two frames are adjacent when they are the
  /// same, when one is the parent of the other in the robot's tree of moving frames (chain
  /// frame i's parent is i − 1, frame 0's the base; a mimic joint's frame's parent is the
  /// frame its joint rides on), or when one is a mimic joint's frame and the other the frame
  /// after its master joint (a parallelogram lever touches the link its master turns: the
  /// closed chain URDF cannot express joins them). Checked: robot link–link on non-adjacent
  /// frames;
  /// links, holders and cutters against workpiece, fixtures and environment (except cutter–
  /// workpiece: that is cutting); holder/cutter against links on non-adjacent frames (a tool
  /// on frame 5 is mounted on link 6 and sits next to link 5, so links on frames 4 and 5 are
  /// not checked against it). Never: workpiece/fixture/environment among themselves, tool
  /// parts among themselves, anything listed in allowed_pairs.
  const std::vector<std::pair<int, int>>& checked_pairs() const;
  /// Robot self-pairs found touching in every sampled configuration and therefore not
  /// checked (SceneDescription::always_colliding_samples), as body indices a < b.
  const std::vector<std::pair<int, int>>& always_colliding_pairs() const;
  /// Memory of the collision models (BVHs, octree) [bytes].
  size_t memory_bytes() const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  explicit CollisionWorld(std::unique_ptr<Impl> impl);
  static absl::Status RemoveAlwaysColliding(const SceneDescription& scene,
                                            const Interrupt* interrupt, CollisionWorld* world);
  std::unique_ptr<Impl> impl_;
};

/// Within this distance [m] the minimum clearance to the cell is measured exactly by
/// default (ClearanceHorizons); beyond it it is reported as a bound. 0: within the margin
/// only, where the check measures anyway. A horizon beyond the margin costs FCL queries near
/// the minimum: on Table 3 (cutter–vise at 25.7 mm) 25 mm made the validation 200× slower
/// (bench/validate_bench BM_ValidateTable3), so it is asked for, not the default.
inline constexpr double kDefaultClearanceHorizon = 0.0;

/// How far [m] a motion check measures the minimum clearance exactly, per group of pairs:
/// `cell` for pairs with a body of the cell (workpiece, fixtures, environment), `self` for
/// the robot's own pairs (link–link, link–tool), whose exact queries on two detailed meshes
/// cost far more (by default only within the margin, where they are findings anyway).
/// A horizon at or below the margin asks for nothing beyond the margin.
struct ClearanceHorizons {
  double cell = kDefaultClearanceHorizon;
  double self = 0;
};

/// The minimum clearance of a group of pairs over the checked states.
struct ClearanceMinimum {
  /// The closest pair measured at the states, or a contact found between them (distance
  /// 0); distance infinity when none was measured. Exact when `exact`: it was within the
  /// horizon, and every pair of the group at every state was measured where it could be
  /// closer or proven farther by its bounds, so it is the minimum over the states to 1%
  /// and 0.1 mm (a measured distance between its witness points). Otherwise an estimate
  /// from above at best: only at_least is known. Between the states the distance can be
  /// smaller (only contacts are guaranteed there).
  Contact closest;
  bool exact = false;
  /// Every pair of the group is at least this far apart at every state [m]: within 1% of
  /// closest when exact, else the horizon (or the margin). Infinity when nothing was
  /// checked, 0 with a contact.
  double at_least = std::numeric_limits<double>::infinity();
};

/// A state of the trajectory to check: time [s] and joint positions [rad].
struct CheckedState {
  double t = 0;
  Joints q = Joints::Zero();
};

/// The trajectory between checked states, for subdivision: the joint positions at time t.
/// Must be exact (the planned trajectory), not an interpolation of the samples.
using StateFunction = Joints (*)(const void* context, double t);

struct MotionCheckResult {
  /// Contacts found (distance ≤ 0) and clearances below the margin, each with the time
  /// they were found at [s]. One entry per pair and state where it holds.
  struct Finding {
    double t = 0;
    Contact contact;
  };
  std::vector<Finding> findings;
  /// The closest pair measured at the checked states, or a contact found between them
  /// (distance 0); distance infinity when nothing was measured. The closer of the groups'.
  Contact closest;
  /// The minimum clearance of the pairs with a body of the cell (workpiece, fixtures,
  /// environment) and of the robot's own pairs (links and tool), each within its horizon.
  ClearanceMinimum clearance, self_clearance;
  size_t exact_queries = 0, skipped_by_bound = 0, subdivisions = 0;
};

/// Per-request scratch of collision queries: allocation-free per state after warm-up.
class CollisionChecker {
 public:
  explicit CollisionChecker(const CollisionWorld& world);
  ~CollisionChecker();

  /// Contacts and clearances below `margin` [m] at one state; replaces *contacts. Witness
  /// points and distances are exact (FCL mesh distance; a body entirely inside another
  /// without intersecting triangles is not seen, FCL has no volume test for meshes).
  void CheckState(const Joints& q, double margin, std::vector<Contact>* contacts);

  /// FCL's discrete collision check of the same checked pairs at one state (fcl::collide,
  /// no margin, no distance, nothing between states): the number of pairs in contact. The
  /// yardstick the motion check's cost is measured against (bench/scene_bench), not a
  /// check cellpath relies on.
  int CountCollidingPairs(const Joints& q);

  /// Whether any checked pair touches at q (FCL's discrete collide, after the bounding spheres
  /// and boxes; nothing between states, no margin), and one such pair: the pair that touched
  /// at this checker's last contact when it touches again, else the first in checked-pair
  /// order (neighbouring states of a map touch alike: 1.4× faster on bench/spin_bench's angle
  /// head). For maps of many states (core/spin/spin_map.h).
  bool FirstContact(const Joints& q, int* body_a, int* body_b);

  /// Checks the motion through `states` (sorted by t): every state and everything between
  /// consecutive states, with `margin` [m] for clearance. `state_at(context, t)` gives exact
  /// intermediate states for subdivision and for the midpoint of each interval (the joint
  /// path length bound is |q_m − q_0| + |q_1 − q_m| + ½|q_0 − 2q_m + q_1| per joint); null
  /// means the joints move linearly between states. Contacts are guaranteed between states
  /// (down to 1e-5 s or 1 µm of motion, where a possible contact is reported as one); the
  /// clearance margin is checked at the states. Replaces *result. Returns early, with a
  /// partial result, once `interrupt` (may be null; checked every 16 states) fires: the
  /// caller asks interrupt->Check() after the call. `horizons`: within these the minimum
  /// clearance of each group is measured exactly (MotionCheckResult::clearance), at the
  /// cost of proving pairs beyond their group's closest distance (at most the horizon)
  /// instead of beyond the margin.
  void CheckMotion(std::span<const CheckedState> states, StateFunction state_at,
                   const void* context, double margin, MotionCheckResult* result,
                   const Interrupt* interrupt = nullptr, const ClearanceHorizons& horizons = {});
  void CheckMotion(const std::vector<CheckedState>& states, StateFunction state_at,
                   const void* context, double margin, MotionCheckResult* result,
                   const Interrupt* interrupt = nullptr, const ClearanceHorizons& horizons = {}) {
    CheckMotion(std::span<const CheckedState>(states), state_at, context, margin, result, interrupt,
                horizons);
  }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cellpath::core
