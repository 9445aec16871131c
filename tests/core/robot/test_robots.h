#pragma once
// Test robots written as tables of URDF joints: the tables produce the URDF text the loader
// reads and, independently of it, a forward kinematics that multiplies the very same xyz/rpy/
// axis numbers with Eigen (no folding, no precomputed steps).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include "core/robot/robot_model.h"

namespace cellpath::core::testing {

inline constexpr double kPi = std::numbers::pi;
inline double Deg(double degrees) { return degrees * kPi / 180.0; }

struct JointSpec {
  std::string name, type, parent, child;
  Vector3 xyz = Vector3::Zero();
  Vector3 rpy = Vector3::Zero();
  Vector3 axis = Vector3::UnitZ();
  double lower = 0, upper = 0;
  std::optional<double> velocity;  // no <limit> at all when unset and type is continuous
};

struct RobotSpec {
  std::string name;
  std::vector<std::string> links;
  std::vector<JointSpec> joints;
};

inline std::string Number(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

inline std::string Triple(const Vector3& v) {
  return Number(v.x()) + " " + Number(v.y()) + " " + Number(v.z());
}

inline std::string ToUrdf(const RobotSpec& robot) {
  std::string xml = "<?xml version=\"1.0\"?>\n<robot name=\"" + robot.name + "\">\n";
  for (const std::string& link : robot.links) xml += "  <link name=\"" + link + "\"/>\n";
  for (const JointSpec& j : robot.joints) {
    xml += "  <joint name=\"" + j.name + "\" type=\"" + j.type + "\">\n";
    xml += "    <parent link=\"" + j.parent + "\"/>\n    <child link=\"" + j.child + "\"/>\n";
    xml += "    <origin xyz=\"" + Triple(j.xyz) + "\" rpy=\"" + Triple(j.rpy) + "\"/>\n";
    if (j.type != "fixed") {
      xml += "    <axis xyz=\"" + Triple(j.axis) + "\"/>\n";
      if (j.type == "revolute" || j.type == "prismatic") {
        xml += "    <limit lower=\"" + Number(j.lower) + "\" upper=\"" + Number(j.upper) +
               "\" effort=\"0\"";
        if (j.velocity) xml += " velocity=\"" + Number(*j.velocity) + "\"";
        xml += "/>\n";
      } else if (j.velocity) {
        xml += "    <limit effort=\"0\" velocity=\"" + Number(*j.velocity) + "\"/>\n";
      }
    }
    xml += "  </joint>\n";
  }
  xml += "</robot>\n";
  return xml;
}

// X = Rz(yaw)·Ry(pitch)·Rx(roll), written out with Eigen's AngleAxis.
inline Isometry3 Origin(const JointSpec& j) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = (Eigen::AngleAxisd(j.rpy.z(), Vector3::UnitZ()) *
                Eigen::AngleAxisd(j.rpy.y(), Vector3::UnitY()) *
                Eigen::AngleAxisd(j.rpy.x(), Vector3::UnitX()))
                   .toRotationMatrix();
  X.translation() = j.xyz;
  return X;
}

// The pose of `link` in `root` with the movable joints, in table order, at q.
inline Isometry3 ReferenceForwardKinematics(const RobotSpec& robot, const std::string& root,
                                            const std::string& link, const Joints& q) {
  // Walk up from link to root through the table, then multiply downwards.
  std::vector<const JointSpec*> path;
  std::string current = link;
  while (current != root) {
    const JointSpec* found = nullptr;
    for (const JointSpec& j : robot.joints) {
      if (j.child == current) found = &j;
    }
    if (found == nullptr) return Isometry3::Identity();
    path.push_back(found);
    current = found->parent;
  }
  std::reverse(path.begin(), path.end());
  Isometry3 X = Isometry3::Identity();
  int index = 0;
  for (const JointSpec* j : path) {
    X = X * Origin(*j);
    if (j->type == "revolute" || j->type == "continuous") {
      X = X * Eigen::AngleAxisd(q[index++], j->axis.normalized());
    }
  }
  return X;
}

// KUKA KR6 R900 sixx-like: axes 1, 4 and 6 point negatively, tool0 pitched by 90°.
inline RobotSpec Kr6Spec() {
  RobotSpec r;
  r.name = "kr6_like";
  r.links = {"base_link", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6", "tool0"};
  const auto rev = [](std::string name, std::string parent, std::string child, Vector3 xyz,
                      Vector3 axis, double lower_deg, double upper_deg, double velocity_deg) {
    JointSpec j;
    j.name = std::move(name);
    j.type = "revolute";
    j.parent = std::move(parent);
    j.child = std::move(child);
    j.xyz = xyz;
    j.axis = axis;
    j.lower = Deg(lower_deg);
    j.upper = Deg(upper_deg);
    j.velocity = Deg(velocity_deg);
    return j;
  };
  r.joints = {
      rev("joint_a1", "base_link", "link_1", {0, 0, 0.400}, {0, 0, -1}, -170, 170, 360),
      rev("joint_a2", "link_1", "link_2", {0.025, 0, 0}, {0, 1, 0}, -190, 45, 300),
      rev("joint_a3", "link_2", "link_3", {0.455, 0, 0}, {0, 1, 0}, -120, 156, 360),
      rev("joint_a4", "link_3", "link_4", {0, 0, 0.035}, {-1, 0, 0}, -185, 185, 381),
      rev("joint_a5", "link_4", "link_5", {0.420, 0, 0}, {0, 1, 0}, -120, 120, 388),
      rev("joint_a6", "link_5", "link_6", {0.080, 0, 0}, {-1, 0, 0}, -350, 350, 615),
  };
  JointSpec tool;
  tool.name = "joint_a6-tool0";
  tool.type = "fixed";
  tool.parent = "link_6";
  tool.child = "tool0";
  tool.rpy = {0, 1.5707963267948966, 0};
  r.joints.push_back(tool);
  return r;
}

// The KR6-like arm on a tilted base (root "world"), with a rotated fixed mount between link 3
// and joint 4 (joint 4's and 5's axes written in that mount's frame), an off-chain link, and
// a tool0 rotated and shifted arbitrarily. Still OPW: only frames differ.
inline RobotSpec RotatedKr6Spec() {
  RobotSpec r = Kr6Spec();
  r.name = "kr6_rotated";
  r.links.push_back("world");
  r.links.push_back("link_3_mount");
  r.links.push_back("cable_box");
  JointSpec world;
  world.name = "world-base_link";
  world.type = "fixed";
  world.parent = "world";
  world.child = "base_link";
  world.xyz = {0.3, -0.2, 0.1};
  world.rpy = {0.1, -0.25, 0.7};
  JointSpec mount;
  mount.name = "link_3-mount";
  mount.type = "fixed";
  mount.parent = "link_3";
  mount.child = "link_3_mount";
  mount.xyz = {0.12, 0, 0.035};
  mount.rpy = {1.5707963267948966, 0, 0};  // Rx(90°): mount y = link_3 z, mount z = −link_3 y
  JointSpec box;
  box.name = "link_1-cable_box";
  box.type = "fixed";
  box.parent = "link_1";
  box.child = "cable_box";
  box.xyz = {-0.1, 0.05, 0.2};
  for (JointSpec& j : r.joints) {
    if (j.name == "joint_a4") {
      j.parent = "link_3_mount";
      j.xyz = Vector3::Zero();
      j.axis = {-1, 0, 0};
    } else if (j.name == "joint_a5") {
      j.xyz = {0.420 - 0.12, 0, 0};
      j.axis = {0, 0, -1};  // link_3's +y in the mount frame
    } else if (j.name == "joint_a6") {
      j.axis = {-1, 0, 0};
    } else if (j.name == "joint_a6-tool0") {
      j.xyz = {0.01, -0.02, 0.15};
      j.rpy = {0.4, 1.1, -0.6};
    }
  }
  r.joints.insert(r.joints.begin(), world);
  r.joints.push_back(mount);
  r.joints.push_back(box);
  return r;
}

// A UR5-like arm: three parallel axes (2, 3, 4) and an offset wrist, so not OPW.
inline RobotSpec Ur5Spec() {
  RobotSpec r;
  r.name = "ur5_like";
  r.links = {"base_link",    "shoulder_link", "upper_arm_link", "forearm_link",
             "wrist_1_link", "wrist_2_link",  "wrist_3_link",   "tool0"};
  const auto rev = [](std::string name, std::string parent, std::string child, Vector3 xyz,
                      Vector3 rpy, Vector3 axis) {
    JointSpec j;
    j.name = std::move(name);
    j.type = "revolute";
    j.parent = std::move(parent);
    j.child = std::move(child);
    j.xyz = xyz;
    j.rpy = rpy;
    j.axis = axis;
    j.lower = -2 * kPi;
    j.upper = 2 * kPi;
    j.velocity = 3.15;
    return j;
  };
  const double h = kPi / 2;
  r.joints = {
      rev("shoulder_pan_joint", "base_link", "shoulder_link", {0, 0, 0.089159}, {0, 0, 0},
          {0, 0, 1}),
      rev("shoulder_lift_joint", "shoulder_link", "upper_arm_link", {0, 0.13585, 0}, {0, h, 0},
          {0, 1, 0}),
      rev("elbow_joint", "upper_arm_link", "forearm_link", {0, -0.1197, 0.425}, {0, 0, 0},
          {0, 1, 0}),
      rev("wrist_1_joint", "forearm_link", "wrist_1_link", {0, 0, 0.39225}, {0, h, 0}, {0, 1, 0}),
      rev("wrist_2_joint", "wrist_1_link", "wrist_2_link", {0, 0.093, 0}, {0, 0, 0}, {0, 0, 1}),
      rev("wrist_3_joint", "wrist_2_link", "wrist_3_link", {0, 0, 0.09465}, {0, 0, 0}, {0, 1, 0}),
  };
  JointSpec tool;
  tool.name = "ee_fixed_joint";
  tool.type = "fixed";
  tool.parent = "wrist_3_link";
  tool.child = "tool0";
  tool.xyz = {0, 0.0823, 0};
  tool.rpy = {0, 0, h};
  r.joints.push_back(tool);
  return r;
}

// A UR5e from its published DH parameters (Universal Robots, "DH parameters for calculations
// of kinematics and dynamics": d1 0.1625, a2 −0.425, a3 −0.3922, d4 0.1333, d5 0.0997,
// d6 0.0996; α = π/2, 0, 0, π/2, −π/2, 0), written as URDF: joint i turns about z of the frame
// Tz(d_{i−1})·Tx(a_{i−1})·Rx(α_{i−1}) of the one before (standard DH), the flange tool0 after
// joint 6's. Joint ranges ±2π, so every joint has 2π copies.
inline RobotSpec Ur5eDhSpec() {
  RobotSpec r;
  r.name = "ur5e_dh";
  r.links = {"base_link", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6", "tool0"};
  const double d[6] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
  const double a[6] = {0, -0.425, -0.3922, 0, 0, 0};
  const double alpha[6] = {kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0};
  for (int i = 0; i < 6; ++i) {
    JointSpec j;
    j.name = "joint_" + std::to_string(i + 1);
    j.type = "revolute";
    j.parent = r.links[i];
    j.child = r.links[i + 1];
    if (i > 0) {
      j.xyz = {a[i - 1], 0, d[i - 1]};
      j.rpy = {alpha[i - 1], 0, 0};
    }
    j.axis = {0, 0, 1};
    j.lower = -2 * kPi;
    j.upper = 2 * kPi;
    j.velocity = 3.14;
    r.joints.push_back(j);
  }
  JointSpec tool;
  tool.name = "flange";
  tool.type = "fixed";
  tool.parent = "link_6";
  tool.child = "tool0";
  tool.xyz = {a[5], 0, d[5]};
  tool.rpy = {alpha[5], 0, 0};
  r.joints.push_back(tool);
  return r;
}

// The URDF rpy of a rotation R = Rz(yaw)·Ry(pitch)·Rx(roll).
inline Vector3 Rpy(const Matrix3& R) {
  const Vector3 ypr = R.eulerAngles(2, 1, 0);
  return {ypr[2], ypr[1], ypr[0]};
}

// The same arm written differently (same motion up to the sign of flipped joints): joint i's
// frame is rotated by a random rotation Q_i (origin·Q_i, axis Q_iᵀ·axis, the next origin
// Q_iᵀ·origin), and the joints in `negate` turn about their negative axis.
inline RobotSpec RewrittenSpec(RobotSpec r, uint32_t seed, const std::vector<int>& negate) {
  r.name += "_rewritten";
  std::mt19937 engine(seed);
  std::normal_distribution<double> normal;
  std::vector<JointSpec*> movable;
  for (JointSpec& j : r.joints) {
    if (j.type == "revolute") movable.push_back(&j);
  }
  for (size_t i = 0; i < movable.size(); ++i) {
    JointSpec& j = *movable[i];
    const Eigen::Quaterniond random(normal(engine), normal(engine), normal(engine), normal(engine));
    const Matrix3 Q = random.normalized().toRotationMatrix();
    const Isometry3 X = Origin(j);
    j.rpy = Rpy(X.linear() * Q);
    j.axis = Q.transpose() * j.axis;
    // Every joint whose parent is this joint's child gets Qᵀ in front of its origin.
    for (JointSpec& next : r.joints) {
      if (next.parent != j.child) continue;
      const Isometry3 Y = Origin(next);
      next.xyz = Q.transpose() * Y.translation();
      next.rpy = Rpy(Q.transpose() * Y.linear());
    }
  }
  for (int i : negate) movable[i]->axis = -movable[i]->axis;
  return r;
}

/// A uniformly random joint vector within the robot's limits.
/// The robot of `spec` (a failure fails the calling test and gives null).
inline std::unique_ptr<RobotModel> LoadSpec(const RobotSpec& spec) {
  absl::StatusOr<RobotModel> robot = RobotModel::FromUrdfString(ToUrdf(spec), spec.name);
  EXPECT_TRUE(robot.ok()) << robot.status();
  if (!robot.ok()) return nullptr;
  return std::make_unique<RobotModel>(*std::move(robot));
}

inline Joints RandomJoints(const RobotModel& robot, std::mt19937* engine) {
  Joints q;
  for (int i = 0; i < kDof; ++i) {
    const JointLimits& l = robot.joints()[i].limits;
    q[i] = std::uniform_real_distribution<double>(l.lower, l.upper)(*engine);
  }
  return q;
}

inline double PositionError(const Isometry3& a, const Isometry3& b) {
  return (a.translation() - b.translation()).norm();
}
inline double AngleError(const Isometry3& a, const Isometry3& b) {
  return RotationAngle(a.linear(), b.linear());
}

inline std::string IrbPath() {
  return std::string(CELLPATH_SHARED_DIR) +
         "/fixtures/robots/abb_irb2400_support/urdf/irb2400.urdf";
}

}  // namespace cellpath::core::testing
