#include "client/job.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "core/toolpath/pose_csv.h"
#include "core/validate/feed_adaptation.h"

namespace cellpath::client {
namespace {

using core::kDof;
constexpr double kDeg = 180.0 / std::numbers::pi;

}  // namespace

std::string ParseJobArgs(int argc, char** argv, const std::vector<std::string>& allowed,
                         JobArgs* args) {
  std::map<std::string, std::optional<double>*> numbers = {{"--feed", &args->feed_mm_per_s},
                                                           {"--tolerance", &args->tolerance_mm},
                                                           {"--period", &args->period_s}};
  std::map<std::string, std::string*> strings = {{"--cell", &args->cell},
                                                 {"--toolpath", &args->toolpath},
                                                 {"--out", &args->out},
                                                 {"--json", &args->json}};
  for (int i = 0; i < argc; ++i) {
    const std::string flag = argv[i];
    bool known = false;
    for (const std::string& a : allowed) known = known || a == flag;
    if (!known) return absl::StrFormat("unknown option '%s'", flag);
    if (flag == "--adapt-feed") {
      args->adapt_feed = true;
      continue;
    }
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
    }
  }
  if (args->cell.empty()) return "--cell is required";
  if (args->toolpath.empty()) return "--toolpath is required";
  return "";
}

std::string RunJob(const JobArgs& args, Job* job) {
  absl::StatusOr<core::Cell> cell = core::LoadCell(args.cell);
  if (!cell.ok()) return std::string(cell.status().message());
  job->cell = std::make_unique<core::Cell>(std::move(*cell));
  absl::StatusOr<core::Toolpath> toolpath = core::ReadPoseCsv(args.toolpath);
  if (!toolpath.ok()) return std::string(toolpath.status().message());
  job->toolpath = std::move(*toolpath);

  core::MotionOptions& options = job->options;
  options = job->cell->motion;
  if (job->toolpath.feed) options.feed = *job->toolpath.feed;
  if (job->toolpath.tolerance) options.tolerance = *job->toolpath.tolerance;
  if (job->toolpath.angular_tolerance) {
    options.angular_tolerance = *job->toolpath.angular_tolerance;
  }
  if (args.feed_mm_per_s) options.feed_override = *args.feed_mm_per_s * 1e-3;
  if (args.tolerance_mm) options.tolerance = *args.tolerance_mm * 1e-3;
  if (args.period_s) options.period = *args.period_s;

  job->ik = std::make_unique<core::InverseKinematics>(job->cell->robot);
  job->context.robot = &job->cell->robot;
  job->context.ik = job->ik.get();
  job->context.X_FT = job->cell->tool.X_FT;
  if (job->toolpath.frame == "workpiece") {
    // Poses in the workpiece frame: X_BP = X_BW · X_WP.
    if (job->cell->workpiece.name.empty()) {
      return job->toolpath.source +
             ": the toolpath is in the workpiece frame, but the cell has no workpiece";
    }
    job->context.X_BP = job->cell->X_WB.inverse() * job->cell->workpiece.X_WP;
  }
  if (!job->ik->analytic()) {
    std::fprintf(stderr, "cellpath: note: numeric IK (%s)\n", job->ik->numeric_reason().c_str());
  }
  if (args.adapt_feed) options.adapt_feed = true;
  if (options.adapt_feed) {
    absl::StatusOr<core::AdaptedTrajectory> adapted =
        core::PlanWithFeedAdaptation(job->context, job->toolpath, options);
    if (!adapted.ok()) return std::string(adapted.status().message());
    job->plan = std::move(adapted->plan);
    job->samples = std::move(adapted->samples);
    return "";
  }
  absl::StatusOr<core::MotionPlan> plan = core::PlanToolpath(job->context, job->toolpath, options);
  if (!plan.ok()) return std::string(plan.status().message());
  job->plan = std::move(*plan);
  absl::StatusOr<std::vector<core::JointSample>> samples =
      core::SampleTrajectory(job->plan, options.period);
  if (!samples.ok()) return std::string(samples.status().message());
  job->samples = std::move(*samples);
  return "";
}

bool WriteTrajectoryCsv(const std::string& path, const Job& job, std::string* error) {
  const core::MotionPlan& plan = job.plan;
  const std::vector<core::JointSample>& samples = job.samples;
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

}  // namespace cellpath::client
