#pragma once
// Test helper: the paper cell (cells/paper) loaded once, with its IK solver and planning
// context, plus small toolpath builders.

#include <memory>
#include <numbers>
#include <string>

#include <gtest/gtest.h>
#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/toolpath/pose_csv.h"

namespace cellpath::core::testing {

inline constexpr double kDeg = std::numbers::pi / 180.0;

struct LoadedCell {
  std::unique_ptr<Cell> cell;
  std::unique_ptr<IkSolver> ik;
  PlanContext context;
};

inline const LoadedCell& PaperCell() {
  static const LoadedCell* loaded = [] {
    auto* l = new LoadedCell;
    absl::StatusOr<Cell> cell = LoadCell(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper");
    if (!cell.ok()) {
      ADD_FAILURE() << cell.status();
      return l;
    }
    l->cell = std::make_unique<Cell>(std::move(*cell));
    l->ik = MakeIkSolver(l->cell->robot);
    l->context.robot = &l->cell->robot;
    l->context.ik = l->ik.get();
    l->context.X_FT = l->cell->tool.X_FT;
    return l;
  }();
  return *loaded;
}

inline Toolpath PaperToolpath(const std::string& name) {
  absl::StatusOr<Toolpath> t =
      ReadPoseCsv(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper/toolpaths/" + name);
  EXPECT_TRUE(t.ok()) << t.status();
  return t.ok() ? *t : Toolpath{};
}

/// A waypoint from the paper's units: mm and degrees.
inline Waypoint PaperWaypoint(double x, double y, double z, double a, double b, double g,
                              int line = 0) {
  Waypoint w;
  w.p = Vector3(x, y, z) * 1e-3;
  w.R = RotationFromPaperAngles(a * kDeg, b * kDeg, g * kDeg);
  w.gamma = g * kDeg;
  w.source_line = line;
  return w;
}

inline MotionOptions OptionsFor(const Toolpath& toolpath) {
  MotionOptions o = PaperCell().cell->motion;
  if (toolpath.tolerance) o.tolerance = *toolpath.tolerance;
  if (toolpath.angular_tolerance) o.angular_tolerance = *toolpath.angular_tolerance;
  if (toolpath.feed) o.feed = *toolpath.feed;
  return o;
}

}  // namespace cellpath::core::testing
