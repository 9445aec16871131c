#pragma once
/// A 6-axis serial robot loaded from URDF: the chain from the base link to the flange,
/// forward kinematics and the geometric Jacobian, and the tree around the chain (links off it,
/// mimic joints that move with a chain joint; LinkFrames). Loaded once, read-only afterwards,
/// shared between threads (pinocchio's Model); per-call scratch lives in the caller.

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include "absl/status/statusor.h"
#include "core/geometry/pose.h"

namespace cellpath::core {
namespace ik_internal {
struct IkChainAccess;
}

inline constexpr int kDof = 6;

/// Largest URDF text accepted [bytes]: real robot descriptions are below 1 MB (meshes are
/// separate files).
inline constexpr std::size_t kMaxUrdfBytes = std::size_t{16} << 20;
/// Deepest nesting of XML elements accepted (a URDF needs 5: robot, link, collision,
/// geometry, mesh). TinyXML, which urdfdom parses with, recurses once per level, so this is
/// checked on the text before it parses (a file nested 100,000 deep overflowed the stack).
inline constexpr int kMaxUrdfDepth = 64;
/// Most links (and most joints) a URDF may have: a robot has tens; the loader's walks are
/// linear or quadratic in them.
inline constexpr std::size_t kMaxUrdfLinks = 1000;

/// Joint positions [rad], velocities [rad/s], accelerations [rad/s²] of the 6 chain joints.
using Joints = Eigen::Matrix<double, kDof, 1>;
/// Geometric Jacobian of a point: rows (v_x, v_y, v_z, ω_x, ω_y, ω_z) in the base frame.
using Jacobian = Eigen::Matrix<double, 6, kDof>;
/// A spatial vector (linear part first, then angular), in the base frame.
using Twist = Eigen::Matrix<double, 6, 1>;

/// Limits of one joint. Position and velocity come from the URDF; acceleration and jerk
/// from the cell (URDF has none), with defaults when the cell is silent.
struct JointLimits {
  double lower = 0;         ///< [rad]
  double upper = 0;         ///< [rad]; upper − lower may exceed 2π
  double velocity = 0;      ///< [rad/s], > 0
  double acceleration = 0;  ///< [rad/s²], > 0
  double jerk = 0;          ///< [rad/s³], > 0
};

/// One movable joint of the chain, in the URDF's own terms.
struct ChainJoint {
  std::string name;        ///< URDF joint name
  std::string child_link;  ///< the link this joint moves
  /// Pose of the joint frame in its parent movable frame (fixed joints before it folded in).
  Isometry3 X_PJ = Isometry3::Identity();
  Vector3 axis = Vector3::UnitZ();  ///< unit rotation axis in the joint frame, sign as in URDF
  JointLimits limits;
};

/// A revolute or continuous joint off the base→flange chain that URDF drives by `<mimic
/// joint="J" multiplier="m" offset="o"/>`: its angle is m·q[master] + o, where `master` is
/// one of the 6 chain joints (a mimic of a mimic is resolved to the chain joint, its
/// multiplier and offset composed). It carries a moving frame of its own, RobotModel frame
/// index kDof + its index in mimic_joints(): a gripper finger, the lever of a parallelogram.
struct MimicJoint {
  std::string name;         ///< URDF joint name
  std::string child_link;   ///< the link this joint moves
  std::string master_name;  ///< the chain joint it follows (after resolving mimic chains)
  int master = 0;           ///< index of that chain joint, 0..5
  double multiplier = 1;
  double offset = 0;  ///< [rad]
  /// The frame the joint rides on: −1 the base, 0..5 the chain frames, kDof + k an earlier
  /// mimic joint's frame.
  int parent_frame = -1;
  /// Pose of the joint frame in its parent frame (fixed joints before it folded in).
  Isometry3 X_PJ = Isometry3::Identity();
  Vector3 axis = Vector3::UnitZ();  ///< unit rotation axis in the joint frame
  /// `<limit lower upper>` of the mimic angle m·q[master] + o [rad]; false for a continuous
  /// joint (no position limit).
  bool has_position_limits = true;
  double lower = 0, upper = 0;
};

/// One URDF `<collision>` element of a link, as data: the geometry is not loaded here (mesh
/// files are read by the scene module). Visual geometry is not kept.
struct CollisionGeometry {
  enum class Type { kMesh, kBox, kCylinder, kSphere };
  Type type = Type::kMesh;
  /// kMesh: the file name as written in the URDF (e.g. `package://pkg/meshes/link_1.stl`).
  std::string filename;
  Vector3 scale = Vector3::Ones();         ///< kMesh: per-axis `<mesh scale>`
  Vector3 size = Vector3::Zero();          ///< kBox: full side lengths [m]
  double radius = 0;                       ///< kCylinder, kSphere [m]
  double length = 0;                       ///< kCylinder, along its z axis [m]
  Isometry3 X_LG = Isometry3::Identity();  ///< `<origin>`: the geometry in the link frame
};

/// A link of the URDF tree with the movable frame it is attached to and its collision
/// geometry.
struct LinkAttachment {
  std::string name;
  /// The moving frame that carries the link: −1 for the base (and everything the chain's
  /// joints do not move), 0..5 for the frames after joint 1..6, kDof + k for the frame of
  /// mimic_joints()[k] (see RobotModel::LinkFrames).
  int frame = -1;
  Isometry3 X_FL = Isometry3::Identity();  ///< pose of the link in that frame
  /// The link's `<collision>` elements in URDF order (empty when it has none).
  std::vector<CollisionGeometry> collisions;
};

struct RobotModelOptions {
  std::string base_link;  ///< empty: the URDF root link
  /// Empty: the leaf below the base with the most movable joints on its path; among several
  /// such leaves a link named "tool0", else "flange", else InvalidArgumentError naming them.
  std::string flange_link;
  /// Defaults for joint acceleration [rad/s²] and jerk [rad/s³] where the cell is silent.
  double default_acceleration = 10.0;
  double default_jerk = 100.0;
};

class RobotModel {
 public:
  /// Loads a URDF file. Errors (InvalidArgumentError / NotFoundError / UnimplementedError)
  /// name the file and the joint or link: not 6 revolute joints between base and flange,
  /// prismatic joints, missing limits, unknown links.
  ///
  /// Fixed joints fold into X_PJ of the next movable joint and into X_6F.
  ///
  /// The base link: any link from which the flange is reached by going up the tree through
  /// fixed joints only, then down through the chain's joints (the URDF root, or a link on a
  /// side branch such as FANUC's `base`, fixed 450 mm above `base_link` beside `link_1`). A
  /// movable joint on the way up is an InvalidArgumentError naming it. Links that the chain's
  /// joints do not move (the base's fixed-joint relatives, anything above the top of its
  /// fixed-joint ancestors) ride on the base frame, with the joints between taken at 0.
  ///
  /// Mimic joints: a revolute or continuous joint off the chain with `<mimic joint="J"
  /// multiplier="m" offset="o"/>` turns by m·q_J + o, J one of the 6 chain joints or a mimic
  /// of one (chains of mimics resolved, multipliers and offsets composed). It gets a moving
  /// frame of its own (mimic_joints(), LinkFrames; links below it and fixed to them ride on
  /// it) and its `<limit lower upper>` bounds m·q_J + o (WithinLimits). Refused: a mimic joint
  /// inside the base→flange chain (UnimplementedError: the chain's FK and IK assume 6
  /// independent joints), a prismatic, floating or planar mimic joint (UnimplementedError), a
  /// mimic joint that carries the base (InvalidArgumentError), a mimic of an unknown joint,
  /// of a joint that is neither a chain joint nor a mimic of one, or a cycle of mimics
  /// (InvalidArgumentError naming both), a multiplier outside [−100, 100] or an offset
  /// outside kJointPositionLimitRange. Other movable joints off the chain (no mimic) are taken
  /// at 0 when placing links(). Continuous joints get position
  /// limits [−4π, 4π] (two turns each way), so that IK's 2π copies stay finite. Every joint
  /// needs `<limit velocity>` > 0. Axes are normalized; a zero axis is an error.
  /// NotFoundError: unreadable file, unknown base or flange link. InvalidArgumentError: XML
  /// or URDF that urdfdom rejects (its messages are included), lower ≥ upper, missing
  /// velocity, zero axis, ambiguous flange, options.default_* outside the joint ranges, a
  /// `<collision>` with an empty mesh filename, a mesh scale whose magnitude is outside
  /// kMeshScaleRange, a box size, cylinder or sphere dimension outside kPrimitiveSizeRange,
  /// an origin outside kCoordinateRange, joint limits outside kJointPositionLimitRange and
  /// kJointVelocityRange (core/common/input_ranges.h); a `<collision>` with no, an empty or an
  /// unknown `<geometry>` (e.g. `<bogus/>`), or one urdfdom dropped (naming the link, as
  /// urdfdom itself drops such elements silently); a joint cycle (naming a joint on it) or a
  /// link that is the child of two joints, found before anything walks the tree; elements
  /// nested deeper than kMaxUrdfDepth (checked before urdfdom parses). ResourceExhaustedError:
  /// more than kMaxUrdfBytes or kMaxUrdfLinks. UnimplementedError: prismatic/floating/planar
  /// joints in the chain, or not exactly 6 revolute joints.
  static absl::StatusOr<RobotModel> FromUrdfFile(const std::string& path,
                                                 const RobotModelOptions& options = {});
  /// As FromUrdfFile, from XML text; `source` names it in messages.
  static absl::StatusOr<RobotModel> FromUrdfString(const std::string& xml,
                                                   const std::string& source,
                                                   const RobotModelOptions& options = {});

  const std::string& name() const { return name_; }
  const std::string& base_link() const { return base_link_; }
  const std::string& flange_link() const { return flange_link_; }
  const std::array<ChainJoint, kDof>& joints() const { return joints_; }
  /// The mimic joints off the chain, parents before children (each one's parent_frame is
  /// −1, a chain frame or an earlier mimic joint's frame).
  const std::vector<MimicJoint>& mimic_joints() const { return mimic_joints_; }
  /// Number of moving frames: the 6 chain frames and one per mimic joint.
  int frame_count() const { return kDof + static_cast<int>(mimic_joints_.size()); }
  /// The parent of moving frame `frame` (0 ≤ frame < frame_count()): frame − 1 for a chain
  /// frame (−1, the base, for the first), parent_frame for a mimic frame.
  int ParentFrame(int frame) const;
  /// The URDF name of the joint that turns moving frame `frame`.
  const std::string& FrameJointName(int frame) const;
  /// The angle of mimic joint k at q: multiplier·q[master] + offset [rad].
  double MimicPosition(int k, const Joints& q) const {
    const MimicJoint& m = mimic_joints_[static_cast<size_t>(k)];
    return m.multiplier * q[m.master] + m.offset;
  }
  /// Every link of the URDF with the frame it rides on (links beside the chain included).
  const std::vector<LinkAttachment>& links() const { return links_; }
  /// Pose of the flange in the frame after joint 6 (fixed joints after it folded in).
  const Isometry3& X_6F() const { return X_6F_; }

  /// Replaces acceleration and jerk limits of joint `index` (cell data). Values must be > 0
  /// and index in [0, 6); otherwise nothing changes (and a debug build asserts).
  void SetDynamicLimits(int index, double acceleration, double jerk);
  /// Replaces the position limits of joint `index` [rad], lower < upper, both finite: for a
  /// model that asks IK for every branch whatever the limits (the spin map's one-turn copy,
  /// core/spin/spin_map.h), not for cell data. Ignored for invalid arguments.
  void SetPositionLimits(int index, double lower, double upper);

  /// Pose of the flange in the base frame, X_BF(q). Allocation-free.
  Isometry3 ForwardKinematics(const Joints& q) const;

  /// The poses in the base frame of the 6 frames after each joint (X_B1 … X_B6).
  void JointFrames(const Joints& q, std::array<Isometry3, kDof>* X_B) const;

  /// The poses in the base frame of every moving frame: X_B[0..5] as JointFrames, then
  /// X_B[kDof + k] of mimic joint k. X_B.size() must be at least frame_count() (a debug
  /// build asserts; a shorter span gets only what fits). Allocation-free: it runs per
  /// sample for collision checking.
  void LinkFrames(const Joints& q, std::span<Isometry3> X_B) const;

  /// The TCP X_BT = X_BF(q)·X_FT, the geometric Jacobian J of the TCP point (base frame,
  /// linear rows first), and the bias J̇(q, q̇)·q̇ so that the TCP acceleration is
  /// J·q̈ + J̇·q̇. Allocation-free.
  void Kinematics(const Joints& q, const Joints& v, const Isometry3& X_FT, Isometry3* X_BT,
                  Jacobian* J, Twist* J_dot_v) const;

  /// The geometric Jacobian of the TCP X_FT (base frame, linear rows first).
  Jacobian TcpJacobian(const Joints& q, const Isometry3& X_FT) const;

  /// True when every chain joint of q is inside [lower − margin, upper + margin], and so is
  /// the angle of every mimic joint with position limits (m·q[master] + o). IK solutions
  /// should pass this (with margin 0 or a small tolerance).
  bool WithinLimits(const Joints& q, double margin = 0.0) const;
  /// The first mimic joint (index k into mimic_joints()) whose angle at q is outside
  /// [lower − margin, upper + margin], or −1.
  int MimicOutsideLimits(const Joints& q, double margin = 0.0) const;

 private:
  friend struct ik_internal::IkChainAccess;
  friend struct RobotModelBuilder;

  // A constant rigid step of the internal chain (rotation, then translation in the parent).
  struct Step {
    Matrix3 R = Matrix3::Identity();
    Vector3 p = Vector3::Zero();
  };

  // Internal frame i is the URDF frame after joint i times align_[i], chosen so that joint i
  // turns about its local +z: X_Bi = step_[0]·Rz(q1)·step_[1]·Rz(q2)···step_[i]·Rz(q_i), and
  // X_BF = X_B6·flange_step_. FK then costs one 3x3 product and a column rotation per joint.
  void InternalFrames(const Joints& q, std::array<Matrix3, kDof>* R,
                      std::array<Vector3, kDof>* p) const;
  // Fills the precomputed steps from joints_ and X_6F_.
  void Precompute();

  std::string name_, base_link_, flange_link_;
  std::array<ChainJoint, kDof> joints_;
  std::vector<LinkAttachment> links_;
  std::vector<MimicJoint> mimic_joints_;
  Isometry3 X_6F_ = Isometry3::Identity();
  std::array<Step, kDof> step_;
  Step flange_step_;
  std::array<Matrix3, kDof> align_;
};

}  // namespace cellpath::core
