#pragma once
/// Invariant checks shared by the libFuzzer targets: a broken invariant prints what broke and
/// aborts, which libFuzzer reports as a crash and saves the input.

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "absl/status/status.h"
#include "core/geometry/pose.h"
#include "core/robot/robot_model.h"

/// Aborts with the condition, the file and the line when `condition` is false.
#define FUZZ_CHECK(condition)                                                                \
  do {                                                                                       \
    if (!(condition)) {                                                                      \
      std::fprintf(stderr, "%s:%d: invariant broken: %s\n", __FILE__, __LINE__, #condition); \
      std::abort();                                                                          \
    }                                                                                        \
  } while (false)

namespace cellpath::fuzz {

/// Every error names what is wrong. With CELLPATH_FUZZ_VERBOSE set (e.g. to check what the
/// seeds reach: `CELLPATH_FUZZ_VERBOSE=1 build-fuzz/fuzz/<target> fuzz/corpus/<target>/*`),
/// prints the outcome of each input.
inline void CheckOutcome(const absl::Status& status) {
  static const bool verbose = std::getenv("CELLPATH_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "outcome: %s\n", status.ToString().c_str());
  FUZZ_CHECK(status.ok() || !status.message().empty());
}

inline bool Finite(double value) { return std::isfinite(value); }
inline bool Positive(double value) { return value > 0 && std::isfinite(value); }

/// A rotation: finite, orthonormal and right-handed within `tolerance`.
inline bool IsRotation(const core::Matrix3& R, double tolerance = 1e-9) {
  return R.allFinite() &&
         (R.transpose() * R - core::Matrix3::Identity()).cwiseAbs().maxCoeff() <= tolerance &&
         std::abs(R.determinant() - 1) <= tolerance;
}

/// A rigid transform: a rotation and a finite translation.
inline bool IsRigid(const core::Isometry3& X) {
  return IsRotation(X.linear()) && X.translation().allFinite();
}

/// What every loaded RobotModel promises (robot_model.h): 6 revolute joints with unit axes,
/// finite limits with lower < upper and velocity, acceleration, jerk > 0; rigid frames; links
/// on frames −1…5 with valid collision geometry; finite forward kinematics at q = 0.
inline void CheckRobotModel(const core::RobotModel& robot) {
  for (const core::ChainJoint& joint : robot.joints()) {
    FUZZ_CHECK(!joint.name.empty());
    FUZZ_CHECK(Finite(joint.limits.lower) && Finite(joint.limits.upper));
    FUZZ_CHECK(joint.limits.lower < joint.limits.upper);
    FUZZ_CHECK(Positive(joint.limits.velocity));
    FUZZ_CHECK(Positive(joint.limits.acceleration) && Positive(joint.limits.jerk));
    FUZZ_CHECK(joint.axis.allFinite() && std::abs(joint.axis.norm() - 1) < 1e-12);
    FUZZ_CHECK(IsRigid(joint.X_PJ));
  }
  FUZZ_CHECK(IsRigid(robot.X_6F()));
  for (const core::LinkAttachment& link : robot.links()) {
    FUZZ_CHECK(link.frame >= -1 && link.frame < robot.frame_count());
    FUZZ_CHECK(link.X_FL.matrix().allFinite());
    for (const core::CollisionGeometry& geometry : link.collisions) {
      FUZZ_CHECK(geometry.X_LG.matrix().allFinite());
      switch (geometry.type) {
        case core::CollisionGeometry::Type::kMesh:
          FUZZ_CHECK(!geometry.filename.empty());
          FUZZ_CHECK(geometry.scale.allFinite() && (geometry.scale.array() != 0).all());
          break;
        case core::CollisionGeometry::Type::kBox:
          FUZZ_CHECK(Positive(geometry.size.x()) && Positive(geometry.size.y()) &&
                     Positive(geometry.size.z()));
          break;
        case core::CollisionGeometry::Type::kCylinder:
          FUZZ_CHECK(Positive(geometry.radius) && Positive(geometry.length));
          break;
        case core::CollisionGeometry::Type::kSphere:
          FUZZ_CHECK(Positive(geometry.radius));
          break;
      }
    }
  }
  for (int k = 0; k < static_cast<int>(robot.mimic_joints().size()); ++k) {
    const core::MimicJoint& mimic = robot.mimic_joints()[static_cast<size_t>(k)];
    FUZZ_CHECK(mimic.master >= 0 && mimic.master < core::kDof);
    // Parents before children: a mimic frame hangs from the base, a chain frame or an earlier
    // mimic frame.
    FUZZ_CHECK(mimic.parent_frame >= -1 && mimic.parent_frame < core::kDof + k);
    FUZZ_CHECK(Finite(mimic.multiplier) && Finite(mimic.offset));
    FUZZ_CHECK(mimic.axis.allFinite() && std::abs(mimic.axis.norm() - 1) < 1e-12);
    FUZZ_CHECK(IsRigid(mimic.X_PJ));
    FUZZ_CHECK(!mimic.has_position_limits || mimic.lower < mimic.upper);
  }
  FUZZ_CHECK(robot.ForwardKinematics(core::Joints::Zero()).matrix().allFinite());
}

}  // namespace cellpath::fuzz
