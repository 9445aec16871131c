// cellpath: the command-line client. For now it plans and validates in-process (core/);
// issue 4 turns it into a gRPC client of cellpathd with the same commands and output.
//
//   cellpath plan --cell DIR --toolpath FILE [--out traj.csv] [--feed MM_PER_S]
//                 [--tolerance MM] [--period S]
//   cellpath validate --cell DIR --toolpath FILE [--json report.json] [--out traj.csv]
//                 [--feed MM_PER_S] [--tolerance MM] [--period S] [--adapt-feed]
//
// Exit codes: 0 pass, 1 violations (plan: a corner out of tolerance or an unreachable pose;
// validate: any error event), 2 bad input (one message naming the file, line and field).

#include <cstdio>
#include <iostream>
#include <numbers>
#include <string>

#include "client/job.h"
#include "client/validate_command.h"
#include "core/motion/summary.h"

namespace cellpath::client {
namespace {

using core::kDof;
constexpr double kDeg = 180.0 / std::numbers::pi;

constexpr char kUsage[] =
    "usage: cellpath plan --cell DIR --toolpath FILE [--out traj.csv] [--feed MM_PER_S]\n"
    "                     [--tolerance MM] [--period S]\n"
    "       cellpath validate --cell DIR --toolpath FILE [--json report.json] [--out traj.csv]\n"
    "                     [--feed MM_PER_S] [--tolerance MM] [--period S] [--adapt-feed]\n";

int BadInput(const std::string& message) {
  std::cerr << "cellpath: " << message << "\n";
  return kExitBadInput;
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
  JobArgs args;
  if (std::string error = ParseJobArgs(
          argc, argv, {"--cell", "--toolpath", "--out", "--feed", "--tolerance", "--period"},
          &args);
      !error.empty()) {
    std::cerr << kUsage;
    return BadInput(error);
  }
  Job job;
  if (std::string error = RunJob(args, &job); !error.empty()) return BadInput(error);
  const core::TrajectorySummary summary = core::Summarize(job.plan, job.samples);
  PrintSummary(job.plan, summary);
  if (!args.out.empty()) {
    std::string error;
    if (!WriteTrajectoryCsv(args.out, job, &error)) return BadInput(error);
    std::printf("wrote %s\n", args.out.c_str());
  }
  bool ok = summary.unreachable_samples == 0;
  for (const core::CornerSummary& c : summary.corners) ok = ok && c.within_tolerance;
  return ok ? kExitPass : kExitViolation;
}

int Validate(int argc, char** argv) {
  JobArgs args;
  if (std::string error = ParseJobArgs(argc, argv,
                                       {"--cell", "--toolpath", "--out", "--json", "--feed",
                                        "--tolerance", "--period", "--adapt-feed"},
                                       &args);
      !error.empty()) {
    std::cerr << kUsage;
    return BadInput(error);
  }
  Job job;
  if (std::string error = RunJob(args, &job); !error.empty()) return BadInput(error);
  std::string error;
  const int code = RunValidation(args, &job, &error);
  if (code == kExitBadInput) return BadInput(error);
  return code;
}

}  // namespace
}  // namespace cellpath::client

int main(int argc, char** argv) {
  using cellpath::client::kUsage;
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cerr << kUsage;
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  if (command == "plan") return cellpath::client::Plan(argc - 2, argv + 2);
  if (command == "validate") return cellpath::client::Validate(argc - 2, argv + 2);
  std::cerr << kUsage;
  return cellpath::client::BadInput("unknown command '" + command + "'");
}
