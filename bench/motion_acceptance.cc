// The acceptance table of the feed schedule (issue 11): for each case, the default plan's
// limit excesses between samples (a 0.25 ms scan of the analytic plan: must be 0), its max
// FK tip deviation against the tolerance, its cycle time against length/feed, and the
// as-programmed plan's and feed adaptation's cycle times and excesses for comparison.
//
//   build/bench/motion_acceptance [--half-limits] [--only NAME] [--no-adapt]
//
// --half-limits: the paper cell with half its joints' accelerations and jerks.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/dense_path.h"
#include "bench/motion_cases.h"
#include "bench/time_optimal_reference.h"
#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/toolpath/toolpath_reader.h"
#include "core/validate/feed_adaptation.h"
#include "core/validate/limit_scan.h"

namespace cellpath::bench {
namespace {

using core::MotionOptions;
using core::Toolpath;

struct Outcome {
  double cycle = 0;
  int v = 0, a = 0, j = 0;
  double max_ratio_j = 0, max_ratio_a = 0, max_ratio_v = 0;
  double deviation = 0, feed_ratio = 0;
  double nominal = 0, length = 0, feed = 0;
  double reference = 0;  // time-optimal (velocity and acceleration) over the same joint path
  int moves = 0;
  std::string error;
};

Outcome Measure(const core::PlanContext& context, const Toolpath& toolpath,
                const MotionOptions& options, bool adapt) {
  Outcome o;
  absl::StatusOr<core::MotionPlan> plan;
  if (adapt) {
    absl::StatusOr<core::AdaptedTrajectory> adapted =
        core::PlanWithFeedAdaptation(context, toolpath, options);
    if (!adapted.ok()) {
      o.error = std::string(adapted.status().message());
      return o;
    }
    plan = std::move(adapted->plan);
  } else {
    plan = core::PlanToolpath(context, toolpath, options);
  }
  if (!plan.ok()) {
    o.error = std::string(plan.status().message());
    return o;
  }
  o.cycle = plan->duration();
  o.nominal = plan->nominal_duration();
  o.moves = plan->move_count();
  for (const core::LinearMove& m : plan->moves) {
    o.length += m.length;
    o.feed = std::max(o.feed, m.feed);
  }
  absl::StatusOr<core::LimitScan> scan = core::ScanPlanLimits(*plan);
  if (!scan.ok()) {
    o.error = std::string(scan.status().message());
    return o;
  }
  o.v = scan->count(core::EventKind::kVelocityLimit);
  o.a = scan->count(core::EventKind::kAccelerationLimit);
  o.j = scan->count(core::EventKind::kJerkLimit);
  for (int k = 0; k < core::kDof; ++k) {
    o.max_ratio_v = std::max(o.max_ratio_v, scan->velocity_ratio[k]);
    o.max_ratio_a = std::max(o.max_ratio_a, scan->acceleration_ratio[k]);
    o.max_ratio_j = std::max(o.max_ratio_j, scan->jerk_ratio[k]);
  }
  o.deviation = scan->max_deviation;
  o.feed_ratio = scan->feed_ratio;
  if (!adapt && !options.as_programmed) {
    // The reference over this plan's joint path, sampled at 1 ms, capped at the programmed
    // feed (bench/time_optimal_reference.h).
    absl::StatusOr<std::vector<core::JointSample>> samples = core::SampleTrajectory(*plan, 1e-3);
    if (samples.ok()) {
      std::vector<double> cap(samples->size());
      for (size_t i = 0; i < samples->size(); ++i) {
        const core::JointSample& s = (*samples)[i];
        cap[i] = plan->move(s.move).feed;
        if (s.blend >= 0) {
          const core::CornerBlend& b = plan->blend(s.blend);
          cap[i] = std::max(plan->move(b.waypoint - 1).feed, plan->move(b.waypoint).feed);
        }
      }
      std::array<double, core::kDof> v{}, a{};
      for (int k = 0; k < core::kDof; ++k) {
        v[k] = context.robot->joints()[k].limits.velocity;
        a[k] = context.robot->joints()[k].limits.acceleration;
      }
      absl::StatusOr<std::vector<PathPoint>> path = PathFromSamples(*samples, cap);
      if (path.ok()) {
        absl::StatusOr<ReferenceResult> r = TimeOptimalDuration(*path, v, a);
        if (r.ok()) o.reference = r->duration;
      }
    }
  }
  return o;
}

int Main(int argc, char** argv) {
  bool half = false, adapt = true;
  std::string only;
  double path_acceleration = 0, path_jerk = 0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--half-limits") == 0) half = true;
    if (std::strcmp(argv[i], "--no-adapt") == 0) adapt = false;
    if (std::strcmp(argv[i], "--only") == 0 && i + 1 < argc) only = argv[++i];
    if (std::strcmp(argv[i], "--path-limits") == 0 && i + 2 < argc) {
      path_acceleration = std::atof(argv[++i]);
      path_jerk = std::atof(argv[++i]);
    }
  }
  const std::string source = CELLPATH_SOURCE_DIR;
  std::unique_ptr<CaseCell> paper = LoadCaseCell(source + "/cells/paper", half);
  std::unique_ptr<CaseCell> deburring = LoadCaseCell(source + "/cells/deburring", half);
  if (paper == nullptr) return 2;
  const std::vector<MotionCase> cases =
      AcceptanceCases(source, CELLPATH_SHARED_DIR, *paper, deburring.get());
  std::printf("%-26s %6s %8s %6s | %9s %7s %7s %8s %8s %6s %8s %6s | %8s %9s | %8s %9s\n", "case",
              "moves", "len mm", "feed", "events", "dev mm", "tol mm", "cycle s", "L/F s", "/L/F",
              "ref s", "/ref", "as-prog", "events", "adapt", "events");
  for (const MotionCase& c : cases) {
    if (!only.empty() && c.name.find(only) == std::string::npos) continue;
    MotionOptions options = c.options;
    if (path_acceleration > 0) {
      options.path_acceleration = path_acceleration;
      options.path_jerk = path_jerk;
    }
    core::PlanContext ctx = c.cell->context;
    ctx.X_BP = c.X_BP;
    options.as_programmed = false;
    const Outcome d = Measure(ctx, c.toolpath, options, false);
    options.as_programmed = true;
    const Outcome p = Measure(ctx, c.toolpath, options, false);
    Outcome f;
    if (adapt) {
      MotionOptions a = options;
      a.adapt_feed = true;
      f = Measure(ctx, c.toolpath, a, true);
    }
    const double lf = d.nominal;
    const auto events = [](const Outcome& o) {
      if (!o.error.empty()) return std::string("error");
      return absl::StrFormat("%d/%d/%d", o.v, o.a, o.j);
    };
    std::printf(
        "%-26s %6d %8.1f %6.0f | %9s %7.4f %7.3f %8.3f %8.3f %6.2f %8.3f %6.2f | %8.3f %9s | %8.3f "
        "%9s\n",
        c.name.c_str(), d.moves, d.length * 1e3, d.feed * 1e3, events(d).c_str(), d.deviation * 1e3,
        options.tolerance * 1e3, d.cycle, lf, d.cycle / lf, d.reference, d.cycle / d.reference,
        p.cycle, events(p).c_str(), f.cycle, adapt ? events(f).c_str() : "-");
    if (!d.error.empty()) std::printf("  default: %s\n", d.error.c_str());
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace cellpath::bench

int main(int argc, char** argv) { return cellpath::bench::Main(argc, argv); }
