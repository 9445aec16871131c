#include "client/validate_command.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "absl/strings/str_format.h"
#include "core/scene/collision_world.h"
#include "core/validate/validation.h"

namespace cellpath::client {
namespace {

using core::Event;
using core::kDof;
constexpr double kDeg = 180.0 / std::numbers::pi;

// Whether an event's value and limit are lengths (mm), angles (deg) or plain numbers.
enum class Unit {
  kMillimetre,
  kDegree,
  kDegreePerSecond,
  kDegreePerSecond2,
  kDegreePerSecond3,
  kNone
};

Unit UnitOf(core::EventKind kind) {
  using core::EventKind;
  switch (kind) {
    case EventKind::kCollision:
    case EventKind::kClearance:
    case EventKind::kShoulderSingularity:
    case EventKind::kDeviation:
      return Unit::kMillimetre;
    case EventKind::kPositionLimit:
    case EventKind::kWristSingularity:
    case EventKind::kElbowSingularity:
    case EventKind::kConfigurationChange:
      return Unit::kDegree;
    case EventKind::kVelocityLimit:
      return Unit::kDegreePerSecond;
    case EventKind::kAccelerationLimit:
      return Unit::kDegreePerSecond2;
    case EventKind::kJerkLimit:
      return Unit::kDegreePerSecond3;
    default:
      return Unit::kNone;
  }
}

double Scale(Unit unit) {
  switch (unit) {
    case Unit::kMillimetre:
      return 1e3;
    case Unit::kNone:
      return 1.0;
    default:
      return kDeg;
  }
}

const char* UnitSuffix(Unit unit) {
  switch (unit) {
    case Unit::kMillimetre:
      return "mm";
    case Unit::kDegree:
      return "deg";
    case Unit::kDegreePerSecond:
      return "deg_per_s";
    case Unit::kDegreePerSecond2:
      return "deg_per_s2";
    case Unit::kDegreePerSecond3:
      return "deg_per_s3";
    case Unit::kNone:
      return "";
  }
  return "";
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += absl::StrFormat("\\u%04x", static_cast<unsigned char>(c));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string JsonNumber(double x) {
  if (!std::isfinite(x)) return "null";
  return absl::StrFormat("%.9g", x);
}

std::string JsonReport(const Job& job, const core::ValidationReport& report) {
  const core::ValidationSummary& s = report.summary;
  const auto& joints = job.cell->robot.joints();
  std::string j = "{\n";
  j += absl::StrFormat("  \"cell\": %s,\n  \"toolpath\": %s,\n", JsonString(job.cell->name),
                       JsonString(job.toolpath.source));
  j += absl::StrFormat("  \"verdict\": \"%s\",\n", s.pass ? "pass" : "fail");
  j += "  \"summary\": {\n";
  j += absl::StrFormat("    \"cycle_time_s\": %s,\n", JsonNumber(s.cycle_time));
  j += absl::StrFormat("    \"samples\": %zu,\n", job.samples.size());
  j += absl::StrFormat("    \"max_deviation_mm\": %s,\n", JsonNumber(s.max_deviation * 1e3));
  j += absl::StrFormat("    \"max_angular_deviation_deg\": %s,\n",
                       JsonNumber(s.max_angular_deviation * kDeg));
  j += absl::StrFormat("    \"min_clearance_mm\": %s,\n", JsonNumber(s.min_clearance * 1e3));
  j += absl::StrFormat("    \"min_clearance_bodies\": [%s, %s],\n", JsonString(s.clearance_body_a),
                       JsonString(s.clearance_body_b));
  j += "    \"joints\": [\n";
  for (int i = 0; i < kDof; ++i) {
    j += absl::StrFormat(
        "      {\"name\": %s, \"position_ratio\": %s, \"velocity_ratio\": %s, "
        "\"acceleration_ratio\": %s, \"jerk_ratio\": %s}%s\n",
        JsonString(joints[i].name), JsonNumber(s.position_ratio[i]),
        JsonNumber(s.velocity_ratio[i]), JsonNumber(s.acceleration_ratio[i]),
        JsonNumber(s.jerk_ratio[i]), i + 1 < kDof ? "," : "");
  }
  j += "    ],\n    \"counts\": {";
  for (int k = 0; k < core::kEventKindCount; ++k) {
    j += absl::StrFormat("%s\"%s\": %d", k ? ", " : "",
                         core::EventKindName(static_cast<core::EventKind>(k)), s.counts[k]);
  }
  j += absl::StrFormat("},\n    \"errors\": %d,\n    \"warnings\": %d\n  },\n", s.errors,
                       s.warnings);
  j += "  \"events\": [";
  for (size_t i = 0; i < report.events.size(); ++i) {
    const Event& e = report.events[i];
    const Unit unit = UnitOf(e.kind);
    const std::string suffix = UnitSuffix(unit);
    const std::string value_key = suffix.empty() ? "value" : "value_" + suffix;
    const std::string limit_key = suffix.empty() ? "limit" : "limit_" + suffix;
    j += absl::StrFormat(
        "%s\n    {\"kind\": \"%s\", \"severity\": \"%s\", \"t_start_s\": %s, \"t_end_s\": %s, "
        "\"move\": %d, \"line\": %d, \"joint\": %s, \"bodies\": [%s, %s], \"%s\": %s, "
        "\"%s\": %s, \"witness_a_mm\": [%s, %s, %s], \"witness_b_mm\": [%s, %s, %s], "
        "\"message\": %s}",
        i ? "," : "", core::EventKindName(e.kind),
        e.severity == core::Severity::kError ? "error" : "warning", JsonNumber(e.t_start),
        JsonNumber(e.t_end), e.move, e.source_line,
        e.joint >= 0 ? JsonString(joints[e.joint].name) : "null", JsonString(e.body_a),
        JsonString(e.body_b), value_key, JsonNumber(e.value * Scale(unit)), limit_key,
        JsonNumber(e.limit * Scale(unit)), JsonNumber(e.p_a.x() * 1e3), JsonNumber(e.p_a.y() * 1e3),
        JsonNumber(e.p_a.z() * 1e3), JsonNumber(e.p_b.x() * 1e3), JsonNumber(e.p_b.y() * 1e3),
        JsonNumber(e.p_b.z() * 1e3), JsonString(e.message));
  }
  j += report.events.empty() ? "]\n}\n" : "\n  ]\n}\n";
  return j;
}

void PrintReport(const Job& job, const core::ValidationReport& report) {
  const core::ValidationSummary& s = report.summary;
  std::printf("verdict           %s (%d errors, %d warnings)\n", s.pass ? "PASS" : "FAIL", s.errors,
              s.warnings);
  std::printf("cycle time        %.3f s (%zu samples)\n", s.cycle_time, job.samples.size());
  std::printf("max deviation     %.4f mm, tool axis %.4f deg\n", s.max_deviation * 1e3,
              s.max_angular_deviation * kDeg);
  const double margin = job.cell->validation.clearance;
  if (std::isfinite(s.min_clearance) && s.min_clearance <= margin) {
    std::printf("min clearance     %.3f mm (%s - %s)\n", s.min_clearance * 1e3,
                s.clearance_body_a.c_str(), s.clearance_body_b.c_str());
  } else if (std::isfinite(s.min_clearance)) {
    // Beyond the margin the bound proved it without exact distances everywhere.
    std::printf("min clearance     > %.3f mm margin (closest measured %.3f mm, %s - %s)\n",
                margin * 1e3, s.min_clearance * 1e3, s.clearance_body_a.c_str(),
                s.clearance_body_b.c_str());
  } else {
    std::printf("min clearance     > %.3f mm everywhere\n", job.cell->validation.clearance * 1e3);
  }
  std::printf("joint   position  velocity  accel    jerk   (worst ratio to limit)\n");
  const auto& joints = job.cell->robot.joints();
  for (int i = 0; i < kDof; ++i) {
    std::printf("  %-9s %6.3f   %6.3f   %6.3f   %6.3f\n", joints[i].name.c_str(),
                s.position_ratio[i], s.velocity_ratio[i], s.acceleration_ratio[i], s.jerk_ratio[i]);
  }
  if (report.events.empty()) return;
  std::printf("events\n  %-8s %-21s %6s %6s %9s  %s\n", "severity", "kind", "move", "line", "t [s]",
              "what");
  for (const Event& e : report.events) {
    std::printf("  %-8s %-21s %6d %6d %9.3f  %s\n",
                e.severity == core::Severity::kError ? "error" : "warning",
                core::EventKindName(e.kind), e.move, e.source_line, e.t_start, e.message.c_str());
  }
}

}  // namespace

int RunValidation(const JobArgs& args, Job* job, std::string* error) {
  absl::StatusOr<core::SceneDescription> scene = core::BuildScene(*job->cell);
  if (!scene.ok()) {
    *error = std::string(scene.status().message());
    return kExitBadInput;
  }
  absl::StatusOr<std::unique_ptr<core::CollisionWorld>> world =
      core::CollisionWorld::Create(job->cell->robot, *scene);
  if (!world.ok()) {
    *error = std::string(world.status().message());
    return kExitBadInput;
  }
  const core::ValidationSettings& v = job->cell->validation;
  core::ValidationOptions options;
  options.position_margins = v.joint_position_margins;
  options.wrist_singularity = v.wrist_singularity;
  options.shoulder_singularity = v.shoulder_singularity;
  options.elbow_singularity = v.elbow_singularity;
  options.min_singular_value = v.min_singular_value;
  options.clearance = v.clearance;
  absl::StatusOr<core::ValidationReport> report =
      core::ValidateTrajectory(job->plan, &job->samples, world->get(), options);
  if (!report.ok()) {
    *error = std::string(report.status().message());
    return kExitBadInput;
  }
  PrintReport(*job, *report);
  for (const auto& [a, b] : (*world)->always_colliding_pairs()) {
    std::printf("note: %s - %s touch in every sampled pose (mesh overlap): not checked\n",
                (*world)->bodies()[a].name.c_str(), (*world)->bodies()[b].name.c_str());
  }
  if (!args.json.empty()) {
    FILE* f = std::fopen(args.json.c_str(), "w");
    const std::string json = JsonReport(*job, *report);
    if (f == nullptr || std::fwrite(json.data(), 1, json.size(), f) != json.size() ||
        std::fclose(f) != 0) {
      *error = absl::StrFormat("cannot write %s", args.json);
      return kExitBadInput;
    }
    std::printf("wrote %s\n", args.json.c_str());
  }
  if (!args.out.empty() && !WriteTrajectoryCsv(args.out, *job, error)) return kExitBadInput;
  return report->summary.pass ? kExitPass : kExitViolation;
}

}  // namespace cellpath::client
