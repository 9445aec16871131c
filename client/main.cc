// cellpath: the command-line client. For now it plans in-process (core/); issue 4 turns it
// into a gRPC client of cellpathd with the same commands and output.
//
//   cellpath plan --cell DIR --toolpath FILE [--out traj.csv] [--feed MM_PER_S]
//                 [--tolerance MM] [--period S]
//
// Exit codes: 0 planned (every corner within tolerance), 1 planned with a violation,
// 2 bad input (one message naming the file, line and field).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/motion/summary.h"
#include "core/toolpath/pose_csv.h"

namespace cellpath::client {
namespace {

using core::kDof;
constexpr double kDeg = 180.0 / std::numbers::pi;
constexpr int kExitViolation = 1, kExitBadInput = 2;

constexpr char kUsage[] =
    "usage: cellpath plan --cell DIR --toolpath FILE [--out traj.csv] [--feed MM_PER_S]\n"
    "                     [--tolerance MM] [--period S]\n";

int BadInput(const std::string& message) {
  std::cerr << "cellpath: " << message << "\n";
  return kExitBadInput;
}

struct PlanArgs {
  std::string cell, toolpath, out;
  std::optional<double> feed_mm_per_s, tolerance_mm, period_s;
};

// Parses `--name value` pairs; returns an error message or empty.
std::string ParsePlanArgs(int argc, char** argv, PlanArgs* args) {
  std::map<std::string, std::optional<double>*> numbers = {{"--feed", &args->feed_mm_per_s},
                                                           {"--tolerance", &args->tolerance_mm},
                                                           {"--period", &args->period_s}};
  std::map<std::string, std::string*> strings = {
      {"--cell", &args->cell}, {"--toolpath", &args->toolpath}, {"--out", &args->out}};
  for (int i = 0; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) return absl::StrFormat("%s needs a value", flag);
    const std::string value = argv[++i];
    if (auto it = strings.find(flag); it != strings.end()) {
      *it->second = value;
    } else if (auto jt = numbers.find(flag); jt != numbers.end()) {
      double x;
      if (!absl::SimpleAtod(value, &x) || !std::isfinite(x)) {
        return absl::StrFormat("%s must be a number, got '%s'", flag, value);
      }
      if (!(x > 0)) return absl::StrFormat("%s must be > 0, got %s", flag, value);
      *jt->second = x;
    } else {
      return absl::StrFormat("unknown option '%s'", flag);
    }
  }
  if (args->cell.empty()) return "--cell is required";
  if (args->toolpath.empty()) return "--toolpath is required";
  return "";
}

bool WriteCsv(const std::string& path, const core::MotionPlan& plan,
              const std::vector<core::JointSample>& samples, std::string* error) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    *error = absl::StrFormat("cannot write %s", path);
    return false;
  }
  std::fputs("t_s", f);
  for (const char* suffix : {"_deg", "_deg_per_s", "_deg_per_s2"}) {
    for (int j = 1; j <= kDof; ++j) std::fprintf(f, ",j%d%s", j, suffix);
  }
  std::fputs(
      ",x_mm,y_mm,z_mm,i,j,k,qw,qx,qy,qz,feed_mm_per_s,deviation_mm,move,line,blend,"
      "flags\n",
      f);
  for (const core::JointSample& s : samples) {
    std::fprintf(f, "%.6f", s.t);
    for (const core::Joints* v : {&s.joints.q, &s.joints.v, &s.joints.a}) {
      for (int j = 0; j < kDof; ++j) std::fprintf(f, ",%.9g", (*v)[j] * kDeg);
    }
    const core::Vector3 axis = s.orientation * core::Vector3::UnitZ();
    const core::PlanWaypoint& target = plan.waypoints[plan.moves[s.move].waypoint];
    std::fprintf(f, ",%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.6f,%.6g,%d,%d,%d,%u\n",
                 s.p.x() * 1e3, s.p.y() * 1e3, s.p.z() * 1e3, axis.x(), axis.y(), axis.z(),
                 s.orientation.w(), s.orientation.x(), s.orientation.y(), s.orientation.z(),
                 s.feed * 1e3, s.deviation * 1e3, target.source_index, target.source_line, s.blend,
                 s.flags);
  }
  const bool ok = std::fclose(f) == 0;
  if (!ok) *error = absl::StrFormat("cannot write %s", path);
  return ok;
}

void PrintSummary(const core::MotionPlan& plan, const core::TrajectorySummary& s) {
  std::printf("cycle time        %.3f s (%zu samples at %.1f ms)\n", s.cycle_time, s.samples,
              plan.options.period * 1e3);
  std::printf("corners           %zu (tolerance %.3f mm, %.3f deg)\n", s.corners.size(),
              plan.options.tolerance * 1e3, plan.options.angular_tolerance * kDeg);
  if (!s.corners.empty()) {
    std::printf("  %8s %6s %10s %12s %12s %14s %12s  %s\n", "waypoint", "line", "T_C [ms]",
                "Eq.17 [ms]", "Eq.16 [mm]", "deviation [mm]", "axis [deg]", "");
    for (const core::CornerSummary& c : s.corners) {
      std::printf("  %8d %6d %10.2f %12.2f %12.4f %14.4f %12.4f  %s\n", c.waypoint, c.source_line,
                  c.duration * 1e3, c.duration_eq17 * 1e3, c.estimate * 1e3, c.deviation * 1e3,
                  c.angular_deviation * kDeg, c.within_tolerance ? "ok" : "OVER TOLERANCE");
    }
  }
  std::printf("straight sections deviation %.3g mm\n", s.straight_deviation * 1e3);
  std::printf("joint  peak speed [deg/s]  limit [deg/s]  ratio   peak accel [deg/s^2]\n");
  const auto& joints = plan.context.robot->joints();
  for (int j = 0; j < kDof; ++j) {
    std::printf("  j%d %-6s %12.2f %14.2f %7.3f %16.1f\n", j + 1, joints[j].name.c_str(),
                s.peak_velocity[j] * kDeg, s.velocity_limit[j] * kDeg,
                s.peak_velocity[j] / s.velocity_limit[j], s.peak_acceleration[j] * kDeg);
  }
  if (s.singular_samples || s.unreachable_samples || s.configuration_changes) {
    std::printf("singular samples %d, unreachable %d, configuration changes %d\n",
                s.singular_samples, s.unreachable_samples, s.configuration_changes);
  }
  for (const core::PlanNote& note : plan.notes) std::printf("note: %s\n", note.message.c_str());
}

int Plan(int argc, char** argv) {
  PlanArgs args;
  if (std::string error = ParsePlanArgs(argc, argv, &args); !error.empty()) {
    std::cerr << kUsage;
    return BadInput(error);
  }
  absl::StatusOr<core::Cell> cell = core::LoadCell(args.cell);
  if (!cell.ok()) return BadInput(std::string(cell.status().message()));
  absl::StatusOr<core::Toolpath> toolpath = core::ReadPoseCsv(args.toolpath);
  if (!toolpath.ok()) return BadInput(std::string(toolpath.status().message()));

  core::MotionOptions options = cell->motion;
  if (toolpath->feed) options.feed = *toolpath->feed;
  if (toolpath->tolerance) options.tolerance = *toolpath->tolerance;
  if (toolpath->angular_tolerance) options.angular_tolerance = *toolpath->angular_tolerance;
  if (args.feed_mm_per_s) options.feed_override = *args.feed_mm_per_s * 1e-3;
  if (args.tolerance_mm) options.tolerance = *args.tolerance_mm * 1e-3;
  if (args.period_s) options.period = *args.period_s;

  const core::InverseKinematics ik(cell->robot);
  core::PlanContext context;
  context.robot = &cell->robot;
  context.ik = &ik;
  context.X_FT = cell->tool.X_FT;
  if (!ik.analytic()) {
    std::fprintf(stderr, "cellpath: note: numeric IK (%s)\n", ik.numeric_reason().c_str());
  }
  absl::StatusOr<core::MotionPlan> plan = core::PlanToolpath(context, *toolpath, options);
  if (!plan.ok()) return BadInput(std::string(plan.status().message()));
  absl::StatusOr<std::vector<core::JointSample>> samples =
      core::SampleTrajectory(*plan, options.period);
  if (!samples.ok()) return BadInput(std::string(samples.status().message()));
  const core::TrajectorySummary summary = core::Summarize(*plan, *samples);
  PrintSummary(*plan, summary);
  if (!args.out.empty()) {
    std::string error;
    if (!WriteCsv(args.out, *plan, *samples, &error)) return BadInput(error);
    std::printf("wrote %s\n", args.out.c_str());
  }
  bool ok = summary.unreachable_samples == 0;
  for (const core::CornerSummary& c : summary.corners) ok = ok && c.within_tolerance;
  return ok ? 0 : kExitViolation;
}

}  // namespace
}  // namespace cellpath::client

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cerr << cellpath::client::kUsage;
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  if (command == "plan") return cellpath::client::Plan(argc - 2, argv + 2);
  std::cerr << cellpath::client::kUsage;
  return cellpath::client::BadInput("unknown command '" + command + "'");
}
