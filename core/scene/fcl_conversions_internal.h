#pragma once
// The only place where cellpath poses and points become FCL transforms and vectors and back
// (pinocchio keeps these in fcl-pinocchio-conversions.hpp). Include from .cc files only.

#include <fcl/common/types.h>
#include <fcl/math/constants.h>

#include "core/geometry/pose.h"

namespace cellpath::core::internal {

/// Our pose X_AB as an FCL transform (same meaning: points of B mapped into A).
inline fcl::Transform3d ToFcl(const Isometry3& X_AB) {
  fcl::Transform3d X = fcl::Transform3d::Identity();
  X.linear() = X_AB.linear();
  X.translation() = X_AB.translation();
  return X;
}

inline fcl::Vector3d ToFcl(const Vector3& p) { return fcl::Vector3d(p.x(), p.y(), p.z()); }

inline Isometry3 FromFcl(const fcl::Transform3d& X_AB) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = X_AB.linear();
  X.translation() = X_AB.translation();
  return X;
}

inline Vector3 FromFcl(const fcl::Vector3d& p) { return Vector3(p.x(), p.y(), p.z()); }

}  // namespace cellpath::core::internal
