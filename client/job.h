#pragma once
// One command-line job: parse the flags, load the cell and the toolpath, plan and sample.
// Shared by `cellpath plan` and `cellpath validate`.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"

namespace cellpath::client {

inline constexpr int kExitPass = 0, kExitViolation = 1, kExitBadInput = 2;

struct JobArgs {
  std::string cell, toolpath, out, json;
  std::optional<double> feed_mm_per_s, tolerance_mm, period_s;
  bool adapt_feed = false;  ///< --adapt-feed
};

/// Parses `--name value` pairs; `allowed` lists the flags the command takes. Returns an
/// error message, or empty.
std::string ParseJobArgs(int argc, char** argv, const std::vector<std::string>& allowed,
                         JobArgs* args);

struct Job {
  std::unique_ptr<core::Cell> cell;
  std::unique_ptr<core::InverseKinematics> ik;
  core::PlanContext context;
  core::MotionOptions options;
  core::Toolpath toolpath;
  core::MotionPlan plan;
  std::vector<core::JointSample> samples;
};

/// Loads, plans and samples. Returns an error message (file, line, field), or empty.
std::string RunJob(const JobArgs& args, Job* job);

/// Writes the sampled trajectory as CSV (mm, deg, mm/s; columns in the README).
bool WriteTrajectoryCsv(const std::string& path, const Job& job, std::string* error);

}  // namespace cellpath::client
