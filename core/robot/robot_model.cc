#include "core/robot/robot_model.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <exception>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include <console_bridge/console.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace cellpath::core {

namespace {

constexpr double kPi = std::numbers::pi;
// Position range given to continuous joints: two turns each way, so that the IK's 2π copies
// stay finite (and fit IkSolutions) while a path may still wind a joint twice around.
constexpr double kContinuousLimit = 4.0 * kPi;

// Collects urdfdom's error messages (it reports through console_bridge, not through its
// return value) so that a parse failure can say why.
class CapturingOutputHandler final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR) return;
    if (!errors_.empty()) errors_ += "; ";
    errors_ += text;
  }
  const std::string& errors() const { return errors_; }

 private:
  std::string errors_;
};

// console_bridge's handler is global state: one parse at a time swaps it.
std::mutex& ParseMutex() {
  static std::mutex mutex;
  return mutex;
}

Isometry3 ToIsometry(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  Isometry3 X = Isometry3::Identity();
  X.linear() = Quaternion(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  X.translation() = Vector3(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

bool IsMimic(const urdf::Joint& joint) {
  return joint.mimic != nullptr && !joint.mimic->joint_name.empty();
}

bool IsRevolute(const urdf::Joint& joint) {
  return (joint.type == urdf::Joint::REVOLUTE || joint.type == urdf::Joint::CONTINUOUS) &&
         !IsMimic(joint);
}

// Joints that move the chain and are not revolute (mimic joints are treated as fixed).
bool IsOtherMovable(const urdf::Joint& joint) {
  if (IsMimic(joint)) return false;
  return joint.type == urdf::Joint::PRISMATIC || joint.type == urdf::Joint::FLOATING ||
         joint.type == urdf::Joint::PLANAR;
}

const char* TypeName(const urdf::Joint& joint) {
  switch (joint.type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

// A rotation whose third column is the unit vector `axis`, exact (a signed permutation) when
// the axis is a coordinate axis, as nearly every URDF has.
Matrix3 AlignZTo(const Vector3& axis) {
  int least = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(axis[k]) < std::abs(axis[least])) least = k;
  }
  Vector3 x = Vector3::Unit(least) - axis[least] * axis;
  x.normalize();
  Matrix3 A;
  A.col(0) = x;
  A.col(1) = axis.cross(x);
  A.col(2) = axis;
  return A;
}

// The <collision> elements of `link` as data. urdfdom keeps them all in collision_array
// (`collision` is its first element); an element without usable geometry is an error.
absl::Status CollectCollisions(const urdf::Link& link, const std::string& where,
                               std::vector<CollisionGeometry>* out) {
  std::vector<urdf::CollisionSharedPtr> elements = link.collision_array;
  if (elements.empty() && link.collision != nullptr) elements.push_back(link.collision);
  for (std::size_t i = 0; i < elements.size(); ++i) {
    const std::string element =
        absl::StrCat(where, ": link '", link.name, "' <collision> #", i + 1);
    const urdf::Collision* collision = elements[i].get();
    if (collision == nullptr || collision->geometry == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat(element, " has no geometry"));
    }
    CollisionGeometry geometry;
    geometry.X_LG = ToIsometry(collision->origin);
    const urdf::Geometry& shape = *collision->geometry;
    const auto positive = [](double value) { return value > 0 && std::isfinite(value); };
    switch (shape.type) {
      case urdf::Geometry::MESH: {
        const auto& mesh = static_cast<const urdf::Mesh&>(shape);
        geometry.type = CollisionGeometry::Type::kMesh;
        geometry.filename = mesh.filename;
        geometry.scale = Vector3(mesh.scale.x, mesh.scale.y, mesh.scale.z);
        if (geometry.filename.empty()) {
          return absl::InvalidArgumentError(absl::StrCat(element, " has an empty mesh filename"));
        }
        if (!geometry.scale.allFinite() || (geometry.scale.array() == 0).any()) {
          return absl::InvalidArgumentError(
              absl::StrCat(element, " has a mesh scale that is zero or not finite"));
        }
        break;
      }
      case urdf::Geometry::BOX: {
        const auto& box = static_cast<const urdf::Box&>(shape);
        geometry.type = CollisionGeometry::Type::kBox;
        geometry.size = Vector3(box.dim.x, box.dim.y, box.dim.z);
        if (!positive(box.dim.x) || !positive(box.dim.y) || !positive(box.dim.z)) {
          return absl::InvalidArgumentError(
              absl::StrCat(element, " has a box size that is not > 0: ", box.dim.x, " ", box.dim.y,
                           " ", box.dim.z, " m"));
        }
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& cylinder = static_cast<const urdf::Cylinder&>(shape);
        geometry.type = CollisionGeometry::Type::kCylinder;
        geometry.radius = cylinder.radius;
        geometry.length = cylinder.length;
        if (!positive(cylinder.radius) || !positive(cylinder.length)) {
          return absl::InvalidArgumentError(absl::StrCat(
              element, " has a cylinder radius or length that is not > 0: ", cylinder.radius,
              " m, ", cylinder.length, " m"));
        }
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto& sphere = static_cast<const urdf::Sphere&>(shape);
        geometry.type = CollisionGeometry::Type::kSphere;
        geometry.radius = sphere.radius;
        if (!positive(sphere.radius)) {
          return absl::InvalidArgumentError(
              absl::StrCat(element, " has a sphere radius that is not > 0: ", sphere.radius, " m"));
        }
        break;
      }
      default:
        return absl::InvalidArgumentError(absl::StrCat(element, " has an unknown geometry type"));
    }
    out->push_back(std::move(geometry));
  }
  return absl::OkStatus();
}

// Walks from `start` up through its parents to the root. urdfdom 3.0 accepts a URDF whose joints
// close a cycle (link a the parent of b and b of a) as long as one other link is a root; a walk
// from a link on or below such a cycle would never end. InvalidArgumentError naming the joint
// that closes the cycle.
absl::Status CheckNoCycleAbove(const urdf::LinkConstSharedPtr& start, const std::string& where) {
  std::set<const urdf::Link*> seen;
  for (urdf::LinkConstSharedPtr link = start; link != nullptr; link = link->getParent()) {
    if (!seen.insert(link.get()).second) {
      const std::string joint = link->parent_joint ? link->parent_joint->name : "?";
      return absl::InvalidArgumentError(absl::StrCat(
          where, ": joint '", joint, "' closes a cycle of links through '", link->name, "'"));
    }
  }
  return absl::OkStatus();
}

// Drops the links' child pointers, which urdfdom holds as shared_ptr: in a URDF with a cycle
// they hold each other, and the model would never be freed.
void BreakLinkCycles(const urdf::ModelInterface& model) {
  std::vector<urdf::LinkSharedPtr> links;
  model.getLinks(links);
  for (const urdf::LinkSharedPtr& link : links) link->child_links.clear();
}

}  // namespace

// Turns a parsed urdfdom model into a RobotModel (a friend, so it can fill the members).
struct RobotModelBuilder {
  static absl::StatusOr<RobotModel> Build(const urdf::ModelInterface& model,
                                          const std::string& source,
                                          const RobotModelOptions& options);
};

absl::StatusOr<RobotModel> RobotModelBuilder::Build(const urdf::ModelInterface& model,
                                                    const std::string& source,
                                                    const RobotModelOptions& options) {
  const std::string where = absl::StrCat("URDF '", source, "'");
  if (!(options.default_acceleration > 0) || !std::isfinite(options.default_acceleration)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "options.default_acceleration must be > 0 rad/s², got ", options.default_acceleration));
  }
  if (!(options.default_jerk > 0) || !std::isfinite(options.default_jerk)) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.default_jerk must be > 0 rad/s³, got ", options.default_jerk));
  }
  urdf::LinkConstSharedPtr root = model.getRoot();
  if (root == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(where, " has no root link"));
  }
  const std::string base_name = options.base_link.empty() ? root->name : options.base_link;
  urdf::LinkConstSharedPtr base = model.getLink(base_name);
  if (base == nullptr) {
    return absl::NotFoundError(
        absl::StrCat(where, " has no link named '", base_name, "' (base_link)"));
  }
  // A base on or below a cycle of links would make the walk down from it endless; one that
  // reaches the root has none below it (a link on a cycle never reaches the root).
  if (absl::Status status = CheckNoCycleAbove(base, where); !status.ok()) return status;

  // Non-fixed joints (revolute, continuous, prismatic, ...) from `base` down to `link`.
  const auto parent_joint = [](const urdf::Link& link) -> const urdf::Joint* {
    return link.parent_joint.get();
  };

  std::string flange_name = options.flange_link;
  if (flange_name.empty()) {
    // The leaves below the base with the most movable joints on their path.
    std::vector<std::string> candidates;
    int best = -1;
    std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack = {{base, 0}};
    while (!stack.empty()) {
      auto [link, movable] = stack.back();
      stack.pop_back();
      if (link->child_links.empty()) {
        if (movable > best) {
          best = movable;
          candidates.clear();
        }
        if (movable == best) candidates.push_back(link->name);
        continue;
      }
      for (const urdf::LinkSharedPtr& child : link->child_links) {
        const urdf::Joint* joint = parent_joint(*child);
        const bool moves = joint != nullptr && (IsRevolute(*joint) || IsOtherMovable(*joint));
        stack.push_back({child, movable + (moves ? 1 : 0)});
      }
    }
    if (candidates.size() == 1) {
      flange_name = candidates.front();
    } else {
      for (const char* preferred : {"tool0", "flange"}) {
        for (const std::string& candidate : candidates) {
          if (candidate == preferred) flange_name = candidate;
        }
        if (!flange_name.empty()) break;
      }
      if (flange_name.empty()) {
        std::sort(candidates.begin(), candidates.end());
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": the flange link is ambiguous, candidates are ",
                         absl::StrJoin(candidates, ", "), "; set flange_link"));
      }
    }
  }
  urdf::LinkConstSharedPtr flange = model.getLink(flange_name);
  if (flange == nullptr) {
    return absl::NotFoundError(
        absl::StrCat(where, " has no link named '", flange_name, "' (flange_link)"));
  }
  if (absl::Status status = CheckNoCycleAbove(flange, where); !status.ok()) return status;

  // The joints from the base down to the flange.
  std::vector<const urdf::Joint*> chain;
  {
    urdf::LinkConstSharedPtr link = flange;
    while (link->name != base_name) {
      const urdf::Joint* joint = parent_joint(*link);
      urdf::LinkConstSharedPtr parent = link->getParent();
      if (joint == nullptr || parent == nullptr) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, ": flange link '", flange_name, "' is not below base link '", base_name, "'"));
      }
      chain.push_back(joint);
      link = parent;
    }
    std::reverse(chain.begin(), chain.end());
  }

  std::vector<std::string> revolute_names;
  for (const urdf::Joint* joint : chain) {
    if (IsOtherMovable(*joint)) {
      return absl::UnimplementedError(absl::StrCat(
          where, ": joint '", joint->name, "' between '", base_name, "' and '", flange_name,
          "' is ", TypeName(*joint), "; only revolute and continuous joints are supported"));
    }
    if (joint->type == urdf::Joint::UNKNOWN) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": joint '", joint->name, "' has an unknown type"));
    }
    if (IsRevolute(*joint)) revolute_names.push_back(joint->name);
  }
  if (revolute_names.size() != static_cast<size_t>(kDof)) {
    return absl::UnimplementedError(
        absl::StrCat(where, ": the chain from '", base_name, "' to '", flange_name, "' has ",
                     revolute_names.size(), " revolute joints (",
                     absl::StrJoin(revolute_names, ", "), "); exactly 6 are required"));
  }

  RobotModel robot;
  robot.name_ = model.getName();
  robot.base_link_ = base_name;
  robot.flange_link_ = flange_name;
  Isometry3 X_accumulated = Isometry3::Identity();
  int index = 0;
  // Which chain frame each chain link rides on (−1: the base).
  std::map<std::string, int> chain_frame_of_link = {{base_name, -1}};
  for (const urdf::Joint* joint : chain) {
    X_accumulated = X_accumulated * ToIsometry(joint->parent_to_joint_origin_transform);
    if (IsRevolute(*joint)) {
      ChainJoint& out = robot.joints_[index];
      out.name = joint->name;
      out.child_link = joint->child_link_name;
      out.X_PJ = X_accumulated;
      X_accumulated = Isometry3::Identity();
      const Vector3 axis(joint->axis.x, joint->axis.y, joint->axis.z);
      const double norm = axis.norm();
      if (!(norm > 1e-12) || !std::isfinite(norm)) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": joint '", joint->name, "' has a zero rotation axis"));
      }
      out.axis = axis / norm;
      JointLimits& limits = out.limits;
      if (joint->type == urdf::Joint::CONTINUOUS) {
        limits.lower = -kContinuousLimit;
        limits.upper = kContinuousLimit;
      } else {
        // urdfdom refuses a revolute joint without <limit>.
        limits.lower = joint->limits ? joint->limits->lower : 0.0;
        limits.upper = joint->limits ? joint->limits->upper : 0.0;
        if (!(limits.lower < limits.upper) || !std::isfinite(limits.lower) ||
            !std::isfinite(limits.upper)) {
          return absl::InvalidArgumentError(
              absl::StrCat(where, ": joint '", joint->name, "' has lower limit ", limits.lower,
                           " rad not below upper limit ", limits.upper, " rad"));
        }
      }
      const double velocity = joint->limits ? joint->limits->velocity : 0.0;
      if (!(velocity > 0) || !std::isfinite(velocity)) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, ": joint '", joint->name,
            "' needs a velocity limit > 0 rad/s (<limit velocity=...>), got ", velocity));
      }
      limits.velocity = velocity;
      limits.acceleration = options.default_acceleration;
      limits.jerk = options.default_jerk;
      chain_frame_of_link[joint->child_link_name] = index;
      ++index;
    } else {
      chain_frame_of_link[joint->child_link_name] = index - 1;
    }
  }
  robot.X_6F_ = X_accumulated;
  robot.Precompute();

  // Every link's pose at q = 0 in the root, then in the chain frame it rides on.
  std::map<std::string, Isometry3> X_root_link;
  std::vector<urdf::LinkConstSharedPtr> order;  // depth-first from the root
  {
    std::vector<urdf::LinkConstSharedPtr> stack = {root};
    X_root_link[root->name] = Isometry3::Identity();
    while (!stack.empty()) {
      urdf::LinkConstSharedPtr link = stack.back();
      stack.pop_back();
      order.push_back(link);
      for (auto it = link->child_links.rbegin(); it != link->child_links.rend(); ++it) {
        const urdf::Joint* joint = parent_joint(**it);
        const Isometry3 X_PC =
            joint ? ToIsometry(joint->parent_to_joint_origin_transform) : Isometry3::Identity();
        X_root_link[(*it)->name] = X_root_link[link->name] * X_PC;
        stack.push_back(*it);
      }
    }
  }
  std::array<Isometry3, kDof + 1> X_root_frame;  // [0]: base, [i + 1]: frame after joint i
  X_root_frame[0] = X_root_link[base_name];
  for (int i = 0; i < kDof; ++i) {
    X_root_frame[i + 1] = X_root_frame[i] * robot.joints_[i].X_PJ;
  }
  for (const urdf::LinkConstSharedPtr& link : order) {
    int frame = -1;
    for (urdf::LinkConstSharedPtr up = link; up != nullptr; up = up->getParent()) {
      auto found = chain_frame_of_link.find(up->name);
      if (found != chain_frame_of_link.end()) {
        frame = found->second;
        break;
      }
    }
    LinkAttachment attachment;
    attachment.name = link->name;
    attachment.frame = frame;
    attachment.X_FL = X_root_frame[frame + 1].inverse(Eigen::Isometry) * X_root_link[link->name];
    if (absl::Status status = CollectCollisions(*link, where, &attachment.collisions);
        !status.ok()) {
      return status;
    }
    robot.links_.push_back(std::move(attachment));
  }
  return robot;
}

absl::StatusOr<RobotModel> RobotModel::FromUrdfString(const std::string& xml,
                                                      const std::string& source,
                                                      const RobotModelOptions& options) {
  try {
    urdf::ModelInterfaceSharedPtr model;
    std::string errors;
    {
      std::lock_guard<std::mutex> lock(ParseMutex());
      CapturingOutputHandler handler;
      console_bridge::useOutputHandler(&handler);
      try {
        model = urdf::parseURDF(xml);
      } catch (...) {
        console_bridge::restorePreviousOutputHandler();
        throw;
      }
      console_bridge::restorePreviousOutputHandler();
      errors = handler.errors();
    }
    if (model == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat(
          "URDF '", source, "' could not be parsed: ", errors.empty() ? "malformed XML" : errors));
    }
    absl::StatusOr<RobotModel> robot = RobotModelBuilder::Build(*model, source, options);
    BreakLinkCycles(*model);
    return robot;
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("URDF '", source, "' could not be parsed: ", e.what()));
  } catch (...) {
    return absl::InternalError(absl::StrCat("URDF '", source, "': unexpected exception"));
  }
}

absl::StatusOr<RobotModel> RobotModel::FromUrdfFile(const std::string& path,
                                                    const RobotModelOptions& options) {
  try {
    std::ifstream file(path, std::ios::binary);
    if (!file) return absl::NotFoundError(absl::StrCat("URDF file '", path, "' cannot be read"));
    std::ostringstream text;
    text << file.rdbuf();
    return FromUrdfString(text.str(), path, options);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("URDF file '", path, "': ", e.what()));
  }
}

void RobotModel::Precompute() {
  Matrix3 previous = Matrix3::Identity();  // align_ of the previous frame
  for (int i = 0; i < kDof; ++i) {
    align_[i] = AlignZTo(joints_[i].axis);
    step_[i].R = previous.transpose() * joints_[i].X_PJ.linear() * align_[i];
    step_[i].p = previous.transpose() * joints_[i].X_PJ.translation();
    previous = align_[i];
  }
  flange_step_.R = previous.transpose() * X_6F_.linear();
  flange_step_.p = previous.transpose() * X_6F_.translation();
}

void RobotModel::SetDynamicLimits(int index, double acceleration, double jerk) {
  assert(index >= 0 && index < kDof && acceleration > 0 && jerk > 0);
  if (index < 0 || index >= kDof || !(acceleration > 0) || !(jerk > 0)) return;
  joints_[index].limits.acceleration = acceleration;
  joints_[index].limits.jerk = jerk;
}

namespace {

// M ← M·Rz(angle) given cos and sin: mixes the first two columns.
inline void RotateColumnsZ(double c, double s, Matrix3* M) {
  for (int r = 0; r < 3; ++r) {
    const double m0 = (*M)(r, 0);
    const double m1 = (*M)(r, 1);
    (*M)(r, 0) = c * m0 + s * m1;
    (*M)(r, 1) = c * m1 - s * m0;
  }
}

}  // namespace

void RobotModel::InternalFrames(const Joints& q, std::array<Matrix3, kDof>* R,
                                std::array<Vector3, kDof>* p) const {
  Matrix3 R_current = step_[0].R;
  Vector3 p_current = step_[0].p;
  RotateColumnsZ(std::cos(q[0]), std::sin(q[0]), &R_current);
  (*R)[0] = R_current;
  (*p)[0] = p_current;
  for (int i = 1; i < kDof; ++i) {
    p_current.noalias() += R_current * step_[i].p;
    const Matrix3 R_next = R_current * step_[i].R;
    R_current = R_next;
    RotateColumnsZ(std::cos(q[i]), std::sin(q[i]), &R_current);
    (*R)[i] = R_current;
    (*p)[i] = p_current;
  }
}

Isometry3 RobotModel::ForwardKinematics(const Joints& q) const {
  Matrix3 R = step_[0].R;
  Vector3 p = step_[0].p;
  RotateColumnsZ(std::cos(q[0]), std::sin(q[0]), &R);
  for (int i = 1; i < kDof; ++i) {
    p.noalias() += R * step_[i].p;
    const Matrix3 R_next = R * step_[i].R;
    R = R_next;
    RotateColumnsZ(std::cos(q[i]), std::sin(q[i]), &R);
  }
  Isometry3 X;
  X.matrix().row(3) << 0, 0, 0, 1;
  X.translation() = p + R * flange_step_.p;
  X.linear() = R * flange_step_.R;
  return X;
}

void RobotModel::JointFrames(const Joints& q, std::array<Isometry3, kDof>* X_B) const {
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  InternalFrames(q, &R, &p);
  for (int i = 0; i < kDof; ++i) {
    Isometry3& X = (*X_B)[i];
    X.matrix().row(3) << 0, 0, 0, 1;
    X.linear() = R[i] * align_[i].transpose();
    X.translation() = p[i];
  }
}

void RobotModel::Kinematics(const Joints& q, const Joints& v, const Isometry3& X_FT,
                            Isometry3* X_BT, Jacobian* J, Twist* J_dot_v) const {
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  InternalFrames(q, &R, &p);
  const Matrix3 R_BF = R[kDof - 1] * flange_step_.R;
  const Vector3 p_BF = p[kDof - 1] + R[kDof - 1] * flange_step_.p;
  const Vector3 p_BT = p_BF + R_BF * X_FT.translation();
  X_BT->matrix().row(3) << 0, 0, 0, 1;
  X_BT->linear() = R_BF * X_FT.linear();
  X_BT->translation() = p_BT;

  // For joint i with unit axis z_i through p_i: J_i = [z_i × (p_T − p_i); z_i]. Its time
  // derivative uses ż_i = ω_{i−1} × z_i (ω_{i−1} = Σ_{k<i} z_k v_k, the angular velocity of
  // the frame carrying axis i) and d/dt (p_T − p_i) = v_T − v_i, where v_i, the velocity of
  // the point p_i fixed in frame i−1, follows v_i = v_{i−1} + ω_{i−1} × (p_i − p_{i−1}).
  std::array<Vector3, kDof> z_dot, v_point;
  Vector3 omega = Vector3::Zero();
  Vector3 velocity = Vector3::Zero();
  for (int i = 0; i < kDof; ++i) {
    const Vector3 z = R[i].col(2);
    if (i > 0) velocity += omega.cross(p[i] - p[i - 1]);
    v_point[i] = velocity;
    z_dot[i] = omega.cross(z);
    omega += z * v[i];
    J->col(i).head<3>() = z.cross(p_BT - p[i]);
    J->col(i).tail<3>() = z;
  }
  const Vector3 v_T = velocity + omega.cross(p_BT - p[kDof - 1]);
  Vector3 linear = Vector3::Zero();
  Vector3 angular = Vector3::Zero();
  for (int i = 0; i < kDof; ++i) {
    const Vector3 z = R[i].col(2);
    linear += v[i] * (z_dot[i].cross(p_BT - p[i]) + z.cross(v_T - v_point[i]));
    angular += v[i] * z_dot[i];
  }
  J_dot_v->head<3>() = linear;
  J_dot_v->tail<3>() = angular;
}

Jacobian RobotModel::TcpJacobian(const Joints& q, const Isometry3& X_FT) const {
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  InternalFrames(q, &R, &p);
  const Matrix3 R_BF = R[kDof - 1] * flange_step_.R;
  const Vector3 p_BT = p[kDof - 1] + R[kDof - 1] * flange_step_.p + R_BF * X_FT.translation();
  Jacobian J;
  for (int i = 0; i < kDof; ++i) {
    const Vector3 z = R[i].col(2);
    J.col(i).head<3>() = z.cross(p_BT - p[i]);
    J.col(i).tail<3>() = z;
  }
  return J;
}

bool RobotModel::WithinLimits(const Joints& q, double margin) const {
  for (int i = 0; i < kDof; ++i) {
    const JointLimits& limits = joints_[i].limits;
    if (!(q[i] >= limits.lower - margin && q[i] <= limits.upper + margin)) return false;
  }
  return true;
}

}  // namespace cellpath::core
