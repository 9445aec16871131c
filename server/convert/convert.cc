#include "server/convert/convert.h"

#include <cmath>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/input_ranges.h"
#include "core/geometry/pose.h"
#include "core/motion/summary.h"
#include "core/validate/validation.h"

namespace cellpath::server::convert {
namespace {

namespace fs = std::filesystem;

constexpr double kUnitNormTolerance = 1e-6;

absl::Status Invalid(const std::string& message) { return absl::InvalidArgumentError(message); }

// "field.sub" with the parent's path.
std::string Join(const std::string& field, const std::string& sub) {
  return field.empty() ? sub : absl::StrCat(field, ".", sub);
}

// A request's number within its range (core/common/input_ranges.h), in the API's unit:
// `options.tolerance_mm must be within [0.0001, 1000] mm, got 1e-300`.
absl::Status CheckRange(const std::string& field, double value, const core::InputRange& range,
                        const core::InputUnit& unit) {
  return core::CheckInputRange(value, range, unit, field);
}

// The unit of an event's value and limit, and the factor from SI to it.
std::pair<const char*, double> EventUnit(core::EventKind kind) {
  using core::EventKind;
  switch (kind) {
    case EventKind::kCollision:
    case EventKind::kClearance:
    case EventKind::kShoulderSingularity:
    case EventKind::kDeviation:
      return {"mm", kMmPerM};
    case EventKind::kPositionLimit:
    case EventKind::kWristSingularity:
    case EventKind::kElbowSingularity:
    case EventKind::kConfigurationChange:
      return {"deg", kDegPerRad};
    case EventKind::kVelocityLimit:
      return {"deg_per_s", kDegPerRad};
    case EventKind::kAccelerationLimit:
      return {"deg_per_s2", kDegPerRad};
    case EventKind::kJerkLimit:
      return {"deg_per_s3", kDegPerRad};
    case EventKind::kFeedReduced:
      return {"mm_per_s", kMmPerM};
    case EventKind::kLowManipulability:
    case EventKind::kUnreachable:
      return {"", 1.0};
  }
  return {"", 1.0};
}

v1::PlanNoteKind NoteKind(core::PlanNoteKind kind) {
  switch (kind) {
    case core::PlanNoteKind::kDroppedPose:
      return v1::PLAN_NOTE_KIND_DROPPED_POSE;
    case core::PlanNoteKind::kUnreachable:
      return v1::PLAN_NOTE_KIND_UNREACHABLE;
    case core::PlanNoteKind::kConfigurationChange:
      return v1::PLAN_NOTE_KIND_CONFIGURATION_CHANGE;
    case core::PlanNoteKind::kJointJump:
      return v1::PLAN_NOTE_KIND_JOINT_JUMP;
    case core::PlanNoteKind::kToleranceNotMet:
      return v1::PLAN_NOTE_KIND_TOLERANCE_NOT_MET;
    case core::PlanNoteKind::kFeedReduced:
      return v1::PLAN_NOTE_KIND_FEED_REDUCED;
    case core::PlanNoteKind::kProgram:
      return v1::PLAN_NOTE_KIND_PROGRAM;
  }
  return v1::PLAN_NOTE_KIND_UNSPECIFIED;
}

// The world bounds of a static scene body, and its triangle count.
void BodyBounds(const core::PreparedCell& cell, const std::string& name, v1::Bounds* bounds,
                int32_t* triangles) {
  for (const core::BodyDescription& body : cell.scene().bodies) {
    if (body.name != name) continue;
    const std::array<core::Vector3, 2> box = body.mesh.Transformed(body.X_FB).Bounds();
    ToProto(box[0], bounds->mutable_min());
    ToProto(box[1], bounds->mutable_max());
    *triangles = static_cast<int32_t>(body.mesh.triangles.size());
    return;
  }
}

std::string FileName(const std::string& path) { return fs::path(path).filename().string(); }

}  // namespace

// ---- requests → core ------------------------------------------------------------------

absl::StatusOr<core::Vector3> FromProto(const v1::Position& position, const std::string& field) {
  const core::Vector3 p(position.x_mm(), position.y_mm(), position.z_mm());
  if (!p.allFinite()) {
    return Invalid(
        absl::StrFormat("%s must be finite, got (%g, %g, %g) mm", field, p.x(), p.y(), p.z()));
  }
  for (const auto& [value, name] :
       {std::pair{p.x(), "x_mm"}, std::pair{p.y(), "y_mm"}, std::pair{p.z(), "z_mm"}}) {
    if (absl::Status s =
            CheckRange(Join(field, name), value, core::kCoordinateRange, core::kUnitMm);
        !s.ok()) {
      return s;
    }
  }
  return p / kMmPerM;
}

absl::StatusOr<core::Matrix3> FromProto(const v1::Quaternion& quaternion,
                                        const std::string& field) {
  const core::Quaternion q(quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z());
  for (const auto& [value, name] : {std::pair{q.w(), "w"}, std::pair{q.x(), "x"},
                                    std::pair{q.y(), "y"}, std::pair{q.z(), "z"}}) {
    if (std::fpclassify(value) == FP_SUBNORMAL) {
      return Invalid(
          absl::StrFormat("%s must not be a denormal number, got %g", Join(field, name), value));
    }
  }
  const double norm = q.norm();
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > kUnitNormTolerance) {
    return Invalid(
        absl::StrFormat("%s must be a unit quaternion, got norm %g (w %g, x %g, y %g, z %g)", field,
                        norm, q.w(), q.x(), q.y(), q.z()));
  }
  return q.normalized().toRotationMatrix();
}

absl::StatusOr<core::Isometry3> FromProto(const v1::ToolPose& pose, const std::string& field,
                                          std::optional<double>* gamma) {
  absl::StatusOr<core::Vector3> p = FromProto(pose.position(), Join(field, "position"));
  if (!p.ok()) return p.status();
  core::Isometry3 X = core::Isometry3::Identity();
  X.translation() = *p;
  switch (pose.orientation_case()) {
    case v1::ToolPose::kQuaternion: {
      absl::StatusOr<core::Matrix3> R = FromProto(pose.quaternion(), Join(field, "quaternion"));
      if (!R.ok()) return R.status();
      X.linear() = *R;
      break;
    }
    case v1::ToolPose::kPaperAngles: {
      const v1::PaperAngles& a = pose.paper_angles();
      if (!std::isfinite(a.alpha_deg()) || !std::isfinite(a.beta_deg()) ||
          !std::isfinite(a.gamma_deg())) {
        return Invalid(absl::StrFormat("%s must be finite, got (%g, %g, %g) deg",
                                       Join(field, "paper_angles"), a.alpha_deg(), a.beta_deg(),
                                       a.gamma_deg()));
      }
      for (const auto& [value, name] :
           {std::pair{a.alpha_deg(), "alpha_deg"}, std::pair{a.beta_deg(), "beta_deg"},
            std::pair{a.gamma_deg(), "gamma_deg"}}) {
        if (absl::Status s = CheckRange(Join(field, absl::StrCat("paper_angles.", name)), value,
                                        core::kAngleRange, core::kUnitDeg);
            !s.ok()) {
          return s;
        }
      }
      X.linear() = core::RotationFromPaperAngles(
          a.alpha_deg() / kDegPerRad, a.beta_deg() / kDegPerRad, a.gamma_deg() / kDegPerRad);
      if (gamma != nullptr) *gamma = a.gamma_deg() / kDegPerRad;
      break;
    }
    case v1::ToolPose::ORIENTATION_NOT_SET:
      return Invalid(absl::StrCat(field, " has no orientation: set quaternion or paper_angles"));
  }
  return X;
}

absl::StatusOr<core::Isometry3> FromProto(const v1::Pose& pose, v1::Frame expected,
                                          const std::string& field) {
  if (pose.frame() != v1::FRAME_UNSPECIFIED && pose.frame() != expected) {
    return Invalid(absl::StrCat(Join(field, "frame"), " must be ", v1::Frame_Name(expected),
                                ", got ", v1::Frame_Name(pose.frame())));
  }
  absl::StatusOr<core::Vector3> p = FromProto(pose.position(), Join(field, "position"));
  if (!p.ok()) return p.status();
  if (!pose.has_orientation()) {
    return Invalid(absl::StrCat(Join(field, "orientation"), " is missing"));
  }
  absl::StatusOr<core::Matrix3> R = FromProto(pose.orientation(), Join(field, "orientation"));
  if (!R.ok()) return R.status();
  core::Isometry3 X = core::Isometry3::Identity();
  X.linear() = *R;
  X.translation() = *p;
  return X;
}

absl::StatusOr<core::Toolpath> FromProto(const v1::InlineToolpath& toolpath,
                                         const std::string& field) {
  core::Toolpath result;
  result.source = toolpath.name().empty() ? "inline" : toolpath.name();
  result.frame = "workpiece";
  if (toolpath.has_feed_mm_per_s()) {
    if (absl::Status s = CheckRange(Join(field, "feed_mm_per_s"), toolpath.feed_mm_per_s(),
                                    core::kFeedRange, core::kUnitMmPerS);
        !s.ok()) {
      return s;
    }
    result.feed = toolpath.feed_mm_per_s() / kMmPerM;
  }
  result.waypoints.reserve(static_cast<size_t>(toolpath.waypoints_size()));
  for (int i = 0; i < toolpath.waypoints_size(); ++i) {
    const v1::ToolpathWaypoint& w = toolpath.waypoints(i);
    const std::string at = absl::StrCat(Join(field, "waypoints"), "[", i, "]");
    core::Waypoint waypoint;
    absl::StatusOr<core::Isometry3> X = FromProto(w.pose(), Join(at, "pose"), &waypoint.gamma);
    if (!X.ok()) return X.status();
    waypoint.p = X->translation();
    waypoint.R = X->linear();
    if (w.has_feed_mm_per_s()) {
      if (absl::Status s = CheckRange(Join(at, "feed_mm_per_s"), w.feed_mm_per_s(),
                                      core::kFeedRange, core::kUnitMmPerS);
          !s.ok()) {
        return s;
      }
      waypoint.feed = w.feed_mm_per_s() / kMmPerM;
    }
    if (w.has_angular_feed_deg_per_s()) {
      if (absl::Status s =
              CheckRange(Join(at, "angular_feed_deg_per_s"), w.angular_feed_deg_per_s(),
                         core::kAngularFeedRange, core::kUnitDegPerS);
          !s.ok()) {
        return s;
      }
      waypoint.angular_feed = w.angular_feed_deg_per_s() / kDegPerRad;
    }
    if (w.source_line() < 0) {
      return Invalid(absl::StrCat(Join(at, "source_line"), " must be >= 0, got ", w.source_line()));
    }
    waypoint.source_line = w.source_line() > 0 ? w.source_line() : i + 1;
    result.waypoints.push_back(waypoint);
  }
  return result;
}

absl::StatusOr<core::ToolpathFormat> FromProto(v1::ToolpathFormat format,
                                               const std::string& file_name,
                                               const std::string& field) {
  switch (format) {
    case v1::TOOLPATH_FORMAT_POSE_CSV:
      return core::ToolpathFormat::kPoseCsv;
    case v1::TOOLPATH_FORMAT_GCODE:
      return core::ToolpathFormat::kGcode;
    case v1::TOOLPATH_FORMAT_APT_CL:
      return core::ToolpathFormat::kAptCl;
    case v1::TOOLPATH_FORMAT_UNSPECIFIED: {
      absl::StatusOr<core::ToolpathFormat> from_name = core::ToolpathFormatFromPath(file_name);
      if (!from_name.ok()) {
        return Invalid(
            absl::StrCat(Join(field, "format"), " is unset and ", from_name.status().message()));
      }
      return *from_name;
    }
    default:
      return Invalid(
          absl::StrCat(Join(field, "format"), " has an unknown value ", static_cast<int>(format)));
  }
}

absl::StatusOr<core::ToolpathReadOptions> ReadOptionsFromProto(const v1::PlanOptions& options,
                                                               const std::string& field) {
  core::ToolpathReadOptions read;
  if (options.has_arc_tolerance_mm()) {
    if (absl::Status s = CheckRange(Join(field, "arc_tolerance_mm"), options.arc_tolerance_mm(),
                                    core::kArcToleranceRange, core::kUnitMm);
        !s.ok()) {
      return s;
    }
    read.arc_tolerance = options.arc_tolerance_mm() / kMmPerM;
  }
  if (options.has_rapid_feed_mm_per_s()) {
    if (absl::Status s =
            CheckRange(Join(field, "rapid_feed_mm_per_s"), options.rapid_feed_mm_per_s(),
                       core::kFeedRange, core::kUnitMmPerS);
        !s.ok()) {
      return s;
    }
    read.rapid_feed = options.rapid_feed_mm_per_s() / kMmPerM;
  }
  switch (options.toolpath_length_unit()) {
    case v1::LENGTH_UNIT_UNSPECIFIED:
    case v1::LENGTH_UNIT_MM:
      read.default_length_unit = core::LengthUnit::kMm;
      break;
    case v1::LENGTH_UNIT_IN:
      read.default_length_unit = core::LengthUnit::kIn;
      break;
    default:
      return Invalid(absl::StrCat(Join(field, "toolpath_length_unit"),
                                  " must be LENGTH_UNIT_MM or LENGTH_UNIT_IN, got ",
                                  v1::LengthUnit_Name(options.toolpath_length_unit())));
  }
  if (options.has_machine()) {
    core::MachineKinematics machine;
    const v1::MachineKinematics& m = options.machine();
    if (m.rotary_axes_size() == 0 || m.rotary_axes_size() > 3) {
      return Invalid(absl::StrCat(Join(field, "machine.rotary_axes"),
                                  " must list 1 to 3 axes, got ", m.rotary_axes_size()));
    }
    for (int i = 0; i < m.rotary_axes_size(); ++i) {
      const v1::RotaryAxis& axis = m.rotary_axes(i);
      const std::string at = Join(field, absl::StrCat("machine.rotary_axes[", i, "]"));
      const std::string& letter = axis.letter();
      if (letter != "A" && letter != "B" && letter != "C") {
        return Invalid(absl::StrCat(at, ".letter must be A, B or C, got '", letter, "'"));
      }
      for (const core::RotaryAxis& other : machine.rotary_axes) {
        if (other.letter == letter[0]) {
          return Invalid(absl::StrCat(at, ".letter '", letter, "' is given twice"));
        }
      }
      core::RotaryAxis out;
      out.letter = letter[0];
      switch (axis.carrier()) {
        case v1::ROTARY_AXIS_CARRIER_TABLE:
          out.carrier = core::RotaryAxisCarrier::kTable;
          break;
        case v1::ROTARY_AXIS_CARRIER_HEAD:
          out.carrier = core::RotaryAxisCarrier::kHead;
          break;
        default:
          return Invalid(absl::StrCat(at, ".carrier must be ROTARY_AXIS_CARRIER_TABLE or ",
                                      "ROTARY_AXIS_CARRIER_HEAD, got ",
                                      v1::RotaryAxisCarrier_Name(axis.carrier())));
      }
      const core::Vector3 d(axis.direction().i(), axis.direction().j(), axis.direction().k());
      if (!d.allFinite() || d.norm() < 1e-9) {
        return Invalid(absl::StrCat(at, ".direction must be a finite nonzero vector, got (", d.x(),
                                    ", ", d.y(), ", ", d.z(), ")"));
      }
      out.direction = d.normalized();
      machine.rotary_axes.push_back(out);
    }
    read.machine = std::move(machine);
  }
  if (options.has_abc_angles()) {
    if (options.abc_angles() && read.machine) {
      return Invalid(absl::StrCat(Join(field, "abc_angles"), " and ", Join(field, "machine"),
                                  " say two things about A B C; give one"));
    }
    read.abc_angles = options.abc_angles();
  }
  switch (options.apt_circle_sense()) {
    case v1::APT_CIRCLE_SENSE_UNSPECIFIED:
      break;
    case v1::APT_CIRCLE_SENSE_CLOCKWISE:
      read.apt_circle_sense = core::AptCircleSense::kClockwise;
      break;
    case v1::APT_CIRCLE_SENSE_COUNTERCLOCKWISE:
      read.apt_circle_sense = core::AptCircleSense::kCounterclockwise;
      break;
    default:
      return Invalid(absl::StrCat(Join(field, "apt_circle_sense"),
                                  " must be CLOCKWISE or "
                                  "COUNTERCLOCKWISE, got ",
                                  options.apt_circle_sense()));
  }
  return read;
}

absl::StatusOr<core::TriangleMesh> FromProto(const v1::Mesh& mesh, const std::string& field,
                                             const MeshParsing& parsing) {
  static const std::pair<v1::MeshFormat, const char*> kExtensions[] = {
      {v1::MESH_FORMAT_STL, ".stl"},
      {v1::MESH_FORMAT_OBJ, ".obj"},
      {v1::MESH_FORMAT_PLY, ".ply"},
      {v1::MESH_FORMAT_COLLADA, ".dae"}};
  std::string name = FileName(mesh.file_name());
  if (name.empty()) name = "workpiece";
  if (mesh.format() != v1::MESH_FORMAT_UNSPECIFIED) {
    const char* extension = nullptr;
    for (const auto& [format, ext] : kExtensions) {
      if (format == mesh.format()) extension = ext;
    }
    if (extension == nullptr) {
      return Invalid(absl::StrCat(Join(field, "format"), " has an unknown value ",
                                  static_cast<int>(mesh.format())));
    }
    if (fs::path(name).extension() != extension) name += extension;
  }
  core::MeshLoadOptions options;
  switch (mesh.length_unit()) {
    case v1::LENGTH_UNIT_UNSPECIFIED:
      break;
    case v1::LENGTH_UNIT_M:
      options.override_collada_unit = true;
      break;
    case v1::LENGTH_UNIT_MM:
      options.unit = core::kMillimetre;
      options.override_collada_unit = true;
      break;
    case v1::LENGTH_UNIT_IN:
      options.unit = core::kInch;
      options.override_collada_unit = true;
      break;
    default:
      return Invalid(absl::StrCat(Join(field, "length_unit"), " has an unknown value ",
                                  static_cast<int>(mesh.length_unit())));
  }
  options.sandbox = parsing.sandbox;
  options.interrupt = parsing.interrupt;
  absl::StatusOr<core::TriangleMesh> loaded =
      core::LoadMeshFromMemory(mesh.content(), name, options);
  if (!loaded.ok()) {
    return absl::Status(loaded.status().code(),
                        absl::StrCat(field, ": ", loaded.status().message()));
  }
  return loaded;
}

absl::StatusOr<core::WorkpieceOverride> FromProto(const v1::WorkpieceOverride& workpiece,
                                                  const std::string& field,
                                                  const MeshParsing& parsing) {
  core::WorkpieceOverride result;
  if (workpiece.has_pose()) {
    absl::StatusOr<core::Isometry3> X =
        FromProto(workpiece.pose(), v1::FRAME_WORLD, Join(field, "pose"));
    if (!X.ok()) return X.status();
    result.X_WP = *X;
  }
  if (workpiece.has_mesh()) {
    absl::StatusOr<core::TriangleMesh> mesh =
        FromProto(workpiece.mesh(), Join(field, "mesh"), parsing);
    if (!mesh.ok()) return mesh.status();
    result.mesh = std::move(*mesh);
  }
  return result;
}

absl::StatusOr<core::PlanJobOptions> FromProto(const v1::PlanOptions& options, bool inline_toolpath,
                                               const std::string& field,
                                               const MeshParsing& parsing) {
  core::PlanJobOptions job;
  struct Ranged {
    bool has;
    double value;
    const char* name;
    core::InputRange range;
    core::InputUnit unit;
    double scale;  // API unit per SI unit
    std::optional<double>* out;
  };
  const Ranged numbers[] = {
      {options.has_tolerance_mm(), options.tolerance_mm(), "tolerance_mm", core::kToleranceRange,
       core::kUnitMm, kMmPerM, &job.tolerance},
      {options.has_angular_tolerance_deg(), options.angular_tolerance_deg(),
       "angular_tolerance_deg", core::kAngularToleranceRange, core::kUnitDeg, kDegPerRad,
       &job.angular_tolerance},
      {options.has_period_s(), options.period_s(), "period_s", core::kPeriodRange, core::kUnitS,
       1.0, &job.period},
      {options.has_feed_override_mm_per_s(), options.feed_override_mm_per_s(),
       "feed_override_mm_per_s", core::kFeedRange, core::kUnitMmPerS, kMmPerM, &job.feed_override},
  };
  for (const Ranged& n : numbers) {
    if (!n.has) continue;
    if (absl::Status s = CheckRange(Join(field, n.name), n.value, n.range, n.unit); !s.ok()) {
      return s;
    }
    *n.out = n.value / n.scale;
  }
  if (options.has_adapt_feed()) job.adapt_feed = options.adapt_feed();
  if (options.has_as_programmed()) job.as_programmed = options.as_programmed();
  switch (options.toolpath_frame()) {
    case v1::TOOLPATH_FRAME_UNSPECIFIED:
      if (inline_toolpath) job.frame = "workpiece";
      break;
    case v1::TOOLPATH_FRAME_BASE:
      job.frame = "base";
      break;
    case v1::TOOLPATH_FRAME_WORKPIECE:
      job.frame = "workpiece";
      break;
    default:
      return Invalid(absl::StrCat(Join(field, "toolpath_frame"), " has an unknown value ",
                                  static_cast<int>(options.toolpath_frame())));
  }
  if (options.has_workpiece()) {
    absl::StatusOr<core::WorkpieceOverride> workpiece =
        FromProto(options.workpiece(), Join(field, "workpiece"), parsing);
    if (!workpiece.ok()) return workpiece.status();
    job.workpiece = std::move(*workpiece);
  }
  job.validate = !options.has_validate() || options.validate();
  if (options.chunk_sample_count() < 0 || options.chunk_sample_count() > 1000) {
    return Invalid(absl::StrCat(Join(field, "chunk_sample_count"), " must be in [0, 1000], got ",
                                options.chunk_sample_count()));
  }
  job.chunk_samples =
      options.chunk_sample_count() == 0 ? 1000 : static_cast<size_t>(options.chunk_sample_count());
  return job;
}

absl::Status AppendFromProto(const v1::JointSampleChunk& chunk, size_t first,
                             JointSampleLayout* layout, core::JointTrajectory* trajectory) {
  const int n = chunk.sample_count();
  const std::string which = absl::StrCat("the chunk from samples[", first, "]");
  if (n < 1) {
    return Invalid(absl::StrCat(which, ": sample_chunk.sample_count must be >= 1, got ", n));
  }
  if (!layout->decided) {
    layout->decided = true;
    layout->velocities = chunk.joint_velocities_deg_per_s_size() > 0;
    layout->accelerations = chunk.joint_accelerations_deg_per_s2_size() > 0;
    trajectory->has_velocities = layout->velocities;
    trajectory->has_accelerations = layout->accelerations;
  }
  struct Column {
    const char* name;
    int size, per_sample;
    bool optional, given;
  };
  for (const Column& c : {
           Column{"times_s", chunk.times_s_size(), 1, false, true},
           Column{"joint_positions_deg", chunk.joint_positions_deg_size(), core::kDof, false, true},
           Column{"joint_velocities_deg_per_s", chunk.joint_velocities_deg_per_s_size(), core::kDof,
                  true, layout->velocities},
           Column{"joint_accelerations_deg_per_s2", chunk.joint_accelerations_deg_per_s2_size(),
                  core::kDof, true, layout->accelerations},
           Column{"moves", chunk.moves_size(), 1, true, chunk.moves_size() > 0},
           Column{"source_lines", chunk.source_lines_size(), 1, true,
                  chunk.source_lines_size() > 0},
       }) {
    const int expected = c.given ? n * c.per_sample : 0;
    if (c.size != expected) {
      const bool decided = c.optional && c.per_sample > 1;  // by the first chunk
      return Invalid(absl::StrFormat(
          "%s: sample_chunk.%s has %d values, expected %d (%s)", which, c.name, c.size, expected,
          !c.given  ? "the first chunk gave none: in every chunk or in none"
          : decided ? absl::StrCat(c.per_sample, " per sample; the first chunk gave them")
                    : absl::StrCat(c.per_sample, " per sample")));
    }
  }
  for (int i = 0; i < n; ++i) {
    const size_t index = first + static_cast<size_t>(i);
    const double t = chunk.times_s(i);
    if (!std::isfinite(t)) {
      return Invalid(absl::StrFormat("samples[%zu].t_s must be finite, got %g", index, t));
    }
    if (absl::Status s = CheckRange(absl::StrFormat("samples[%zu].t_s", index), t,
                                    core::kSampleTimeRange, core::kUnitS);
        !s.ok()) {
      return s;
    }
    core::JointSample sample;
    sample.t = t;
    struct Vector {
      const google::protobuf::RepeatedField<double>& values;
      const char* name;
      bool given;
      core::InputRange range;
      core::InputUnit unit;
      core::Joints* out;
    };
    for (const Vector& v : {
             Vector{chunk.joint_positions_deg(), "joint_positions_deg", true,
                    core::kJointSamplePositionRange, core::kUnitDeg, &sample.joints.q},
             Vector{chunk.joint_velocities_deg_per_s(), "joint_velocities_deg_per_s",
                    layout->velocities, core::kJointSampleVelocityRange, core::kUnitDegPerS,
                    &sample.joints.v},
             Vector{chunk.joint_accelerations_deg_per_s2(), "joint_accelerations_deg_per_s2",
                    layout->accelerations, core::kJointSampleAccelerationRange, core::kUnitDegPerS2,
                    &sample.joints.a},
         }) {
      if (!v.given) continue;
      for (int j = 0; j < core::kDof; ++j) {
        const double value = v.values[core::kDof * i + j];
        if (!std::isfinite(value)) {
          return Invalid(absl::StrFormat("samples[%zu].%s[%d] must be finite, got %g", index,
                                         v.name, j, value));
        }
        if (absl::Status s = CheckRange(absl::StrFormat("samples[%zu].%s[%d]", index, v.name, j),
                                        value, v.range, v.unit);
            !s.ok()) {
          return s;
        }
        (*v.out)[j] = value / kDegPerRad;
      }
    }
    trajectory->samples.push_back(sample);
    trajectory->origins.push_back({chunk.moves_size() > 0 ? chunk.moves(i) : -1,
                                   chunk.source_lines_size() > 0 ? chunk.source_lines(i) : 0});
  }
  return absl::OkStatus();
}

// ---- core → responses -----------------------------------------------------------------

void ToProto(const core::Vector3& p, v1::Position* out) {
  out->set_x_mm(p.x() * kMmPerM);
  out->set_y_mm(p.y() * kMmPerM);
  out->set_z_mm(p.z() * kMmPerM);
}

void ToProto(const core::Matrix3& R, v1::Quaternion* out) {
  const core::Quaternion q(R);
  out->set_w(q.w());
  out->set_x(q.x());
  out->set_y(q.y());
  out->set_z(q.z());
}

void ToProto(const core::Isometry3& X, v1::Frame frame, v1::Pose* out) {
  out->set_frame(frame);
  ToProto(core::Vector3(X.translation()), out->mutable_position());
  ToProto(core::Matrix3(X.linear()), out->mutable_orientation());
}

v1::SolverKind ToProto(core::IkFamily family) {
  switch (family) {
    case core::IkFamily::kOpw:
      return v1::SOLVER_KIND_ANALYTIC;
    case core::IkFamily::kThreeParallel:
      return v1::SOLVER_KIND_THREE_PARALLEL;
    case core::IkFamily::kNumeric:
      return v1::SOLVER_KIND_NUMERIC;
  }
  return v1::SOLVER_KIND_UNSPECIFIED;
}

void ToProto(const core::Configuration& configuration, v1::Configuration* out) {
  out->set_shoulder(configuration.shoulder);
  out->set_elbow(configuration.elbow);
  out->set_wrist(configuration.wrist);
}

void ToProto(const core::Event& event, const core::RobotModel& robot, v1::Event* out) {
  out->set_kind(static_cast<v1::EventKind>(static_cast<int>(event.kind) + 1));
  out->set_severity(event.severity == core::Severity::kError ? v1::SEVERITY_ERROR
                                                             : v1::SEVERITY_WARNING);
  out->set_move(event.move);
  out->set_source_line(event.source_line);
  out->set_t_start_s(event.t_start);
  out->set_t_end_s(event.t_end);
  if (event.joint >= 0 && event.joint < robot.frame_count()) {
    // 1..6 the chain joints, 7.. the mimic joints (in URDF tree order).
    out->set_joint_name(robot.FrameJointName(event.joint));
    out->set_joint_number(event.joint + 1);
  }
  out->set_body_a(event.body_a);
  out->set_body_b(event.body_b);
  const auto [unit, scale] = EventUnit(event.kind);
  out->set_value(event.value * scale);
  out->set_limit(event.limit * scale);
  out->set_unit(unit);
  if (!event.body_a.empty()) {
    ToProto(event.p_a, out->mutable_witness_a());
    ToProto(event.p_b, out->mutable_witness_b());
  }
  out->set_message(event.message);
}

void ToProto(const core::ValidationSummary& summary, const core::PreparedCell& cell,
             const std::vector<std::pair<std::string, std::string>>& unchecked_pairs,
             v1::ValidationSummary* out) {
  out->set_pass(summary.pass);
  out->set_error_count(summary.errors);
  out->set_warning_count(summary.warnings);
  for (int k = 0; k < core::kEventKindCount; ++k) {
    v1::EventCount* count = out->add_event_counts();
    count->set_kind(static_cast<v1::EventKind>(k + 1));
    count->set_count(summary.counts[static_cast<size_t>(k)]);
  }
  out->set_max_deviation_mm(summary.max_deviation * kMmPerM);
  out->set_max_angular_deviation_deg(summary.max_angular_deviation * kDegPerRad);
  out->set_unreachable_sample_count(summary.unreachable_samples);
  out->set_max_unreachable_deviation_mm(summary.max_unreachable_deviation * kMmPerM);
  if (std::isfinite(summary.min_clearance)) {
    out->set_min_clearance_mm(summary.min_clearance * kMmPerM);
    out->set_clearance_body_a(summary.clearance_body_a);
    out->set_clearance_body_b(summary.clearance_body_b);
  }
  out->set_clearance_margin_mm(cell.cell().validation.clearance * kMmPerM);
  for (const auto& [group, to] :
       {std::pair{&summary.clearance, out->mutable_clearance()},
        std::pair{&summary.self_clearance, out->mutable_self_clearance()}}) {
    if (!std::isfinite(group->at_least)) continue;  // nothing checked
    if (std::isfinite(group->distance)) {
      to->set_min_mm(group->distance * kMmPerM);
      to->set_body_a(group->body_a);
      to->set_body_b(group->body_b);
    }
    to->set_exact(group->exact);
    to->set_at_least_mm(group->at_least * kMmPerM);
    to->set_horizon_mm(group->horizon * kMmPerM);
  }
  const auto& joints = cell.cell().robot.joints();
  for (size_t j = 0; j < joints.size(); ++j) {
    v1::JointRatios* r = out->add_joint_ratios();
    r->set_joint_name(joints[j].name);
    r->set_position_ratio(summary.position_ratio[j]);
    r->set_velocity_ratio(summary.velocity_ratio[j]);
    r->set_acceleration_ratio(summary.acceleration_ratio[j]);
    r->set_jerk_ratio(summary.jerk_ratio[j]);
  }
  for (const auto& [a, b] : unchecked_pairs) out->add_unchecked_pairs(absl::StrCat(a, "|", b));
}

void ToProto(const core::CornerSummary& c, v1::CornerSummary* out) {
  out->set_waypoint(c.waypoint);
  out->set_source_line(c.source_line);
  out->set_duration_s(c.duration);
  out->set_duration_eq17_s(c.duration_eq17);
  out->set_estimate_mm(c.estimate * kMmPerM);
  out->set_deviation_mm(c.deviation * kMmPerM);
  out->set_angular_deviation_deg(c.angular_deviation * kDegPerRad);
  out->set_tolerance_mm(c.tolerance * kMmPerM);
  out->set_angular_tolerance_deg(c.angular_tolerance * kDegPerRad);
  out->set_within_tolerance(c.within_tolerance);
}

void ToProto(const core::TrajectorySummary& summary, const core::RobotModel& robot,
             v1::TrajectorySummary* out) {
  out->set_cycle_time_s(summary.cycle_time);
  out->set_programmed_cycle_time_s(summary.programmed_cycle_time);
  out->set_sample_count(static_cast<int64_t>(summary.samples));
  for (const core::CornerSummary& c : summary.corners) ToProto(c, out->add_corners());
  out->set_straight_deviation_mm(summary.straight_deviation * kMmPerM);
  for (size_t j = 0; j < robot.joints().size(); ++j) {
    v1::JointPeaks* p = out->add_joint_peaks();
    p->set_joint_name(robot.joints()[j].name);
    p->set_peak_velocity_deg_per_s(summary.peak_velocity[j] * kDegPerRad);
    p->set_velocity_limit_deg_per_s(summary.velocity_limit[j] * kDegPerRad);
    p->set_peak_acceleration_deg_per_s2(summary.peak_acceleration[j] * kDegPerRad);
    p->set_acceleration_limit_deg_per_s2(summary.acceleration_limit[j] * kDegPerRad);
  }
  out->set_singular_sample_count(summary.singular_samples);
  out->set_unreachable_sample_count(summary.unreachable_samples);
  out->set_configuration_change_count(summary.configuration_changes);
}

void ToProto(const core::PlanNote& note, v1::PlanNote* out) {
  out->set_kind(NoteKind(note.kind));
  out->set_waypoint(note.waypoint);
  out->set_source_line(note.source_line);
  out->set_message(note.message);
  if (note.kind == core::PlanNoteKind::kProgram) out->set_warning(note.value != 0);
}

namespace {

// `field` resized to n × `per_sample` elements; their storage.
template <typename T>
T* Column(google::protobuf::RepeatedField<T>* field, size_t n, int per_sample) {
  field->Resize(static_cast<int>(n) * per_sample, T{});
  return field->mutable_data();
}

}  // namespace

void ToProto(size_t first, std::span<const core::JointSample> samples,
             std::span<const core::Vector3> waypoint_positions,
             std::span<const core::CornerSummary> corners, v1::SampleChunk* out) {
  // Few, and reused messages keep their elements: no allocation once the chunk has held as
  // many.
  auto* points = out->mutable_waypoint_positions();
  while (points->size() > static_cast<int>(waypoint_positions.size())) points->RemoveLast();
  for (size_t i = 0; i < waypoint_positions.size(); ++i) {
    ToProto(waypoint_positions[i], static_cast<int>(i) < points->size()
                                       ? points->Mutable(static_cast<int>(i))
                                       : points->Add());
  }
  auto* summaries = out->mutable_corners();
  while (summaries->size() > static_cast<int>(corners.size())) summaries->RemoveLast();
  for (size_t i = 0; i < corners.size(); ++i) {
    ToProto(corners[i], static_cast<int>(i) < summaries->size()
                            ? summaries->Mutable(static_cast<int>(i))
                            : summaries->Add());
  }
  const size_t n = samples.size();
  out->set_first_sample_index(static_cast<int64_t>(first));
  out->set_sample_count(static_cast<int32_t>(n));
  double* t = Column(out->mutable_times_s(), n, 1);
  double* q = Column(out->mutable_joint_positions_deg(), n, core::kDof);
  double* v = Column(out->mutable_joint_velocities_deg_per_s(), n, core::kDof);
  double* a = Column(out->mutable_joint_accelerations_deg_per_s2(), n, core::kDof);
  double* p = Column(out->mutable_tcp_positions_mm(), n, 3);
  double* axis = Column(out->mutable_tool_axes(), n, 3);
  double* o = Column(out->mutable_tcp_orientations(), n, 4);
  double* feed = Column(out->mutable_feeds_mm_per_s(), n, 1);
  double* programmed_feed = Column(out->mutable_programmed_feeds_mm_per_s(), n, 1);
  double* deviation = Column(out->mutable_deviations_mm(), n, 1);
  int32_t* move = Column(out->mutable_moves(), n, 1);
  int32_t* line = Column(out->mutable_source_lines(), n, 1);
  int32_t* corner = Column(out->mutable_corner_indices(), n, 1);
  int32_t* configuration = Column(out->mutable_configurations(), n, 3);
  uint32_t* flags = Column(out->mutable_status_flags(), n, 1);
  for (size_t i = 0; i < n; ++i) {
    const core::JointSample& s = samples[i];
    t[i] = s.t;
    for (int j = 0; j < core::kDof; ++j) {
      q[core::kDof * i + j] = s.joints.q[j] * kDegPerRad;
      v[core::kDof * i + j] = s.joints.v[j] * kDegPerRad;
      a[core::kDof * i + j] = s.joints.a[j] * kDegPerRad;
    }
    const core::Vector3 z = s.orientation * core::Vector3::UnitZ();
    for (int k = 0; k < 3; ++k) {
      p[3 * i + k] = s.p[k] * kMmPerM;
      axis[3 * i + k] = z[k];
    }
    o[4 * i + 0] = s.orientation.w();
    o[4 * i + 1] = s.orientation.x();
    o[4 * i + 2] = s.orientation.y();
    o[4 * i + 3] = s.orientation.z();
    feed[i] = s.feed * kMmPerM;
    programmed_feed[i] = s.programmed_feed * kMmPerM;
    deviation[i] = s.deviation * kMmPerM;
    move[i] = s.source_index;
    line[i] = s.source_line;
    corner[i] = s.blend;
    configuration[3 * i + 0] = s.configuration.shoulder;
    configuration[3 * i + 1] = s.configuration.elbow;
    configuration[3 * i + 2] = s.configuration.wrist;
    flags[i] = s.flags;
  }
}

void ToProto(const core::PreparedCell& cell, google::protobuf::RepeatedPtrField<v1::Joint>* out) {
  const auto& joints = cell.cell().robot.joints();
  for (size_t j = 0; j < joints.size(); ++j) {
    v1::Joint* joint = out->Add();
    joint->set_name(joints[j].name);
    v1::JointLimits* l = joint->mutable_limits();
    const core::JointLimits& limits = joints[j].limits;
    l->set_lower_deg(limits.lower * kDegPerRad);
    l->set_upper_deg(limits.upper * kDegPerRad);
    l->set_velocity_deg_per_s(limits.velocity * kDegPerRad);
    l->set_acceleration_deg_per_s2(limits.acceleration * kDegPerRad);
    l->set_jerk_deg_per_s3(limits.jerk * kDegPerRad);
    l->set_position_margin_deg(cell.cell().validation.joint_position_margins[j] * kDegPerRad);
  }
}

void ToProto(const core::PreparedCell& prepared, const std::string& cell_id, v1::Cell* out) {
  const core::Cell& cell = prepared.cell();
  out->set_cell_id(cell_id);
  out->set_name(cell.name);
  out->set_description(cell.description);
  v1::Robot* robot = out->mutable_robot();
  robot->set_name(cell.robot.name());
  robot->set_base_link(cell.robot.base_link());
  robot->set_flange_link(cell.robot.flange_link());
  ToProto(prepared, robot->mutable_joints());
  const core::IkSolver& ik = prepared.ik();
  robot->set_solver_kind(ToProto(ik.family()));
  if (ik.family() == core::IkFamily::kNumeric) robot->set_numeric_reason(ik.reason());
  robot->set_solver_reason(ik.reason());
  robot->set_configurations_defined(ik.has_configurations());
  ToProto(cell.X_WB, v1::FRAME_WORLD, out->mutable_base_pose());

  v1::Tool* tool = out->mutable_tool();
  tool->set_name(cell.tool.name);
  ToProto(cell.tool.X_FT, v1::FRAME_FLANGE, tool->mutable_tcp_pose());
  for (const core::ToolPart& p : cell.tool.parts) {
    v1::ToolPart* part = tool->add_parts();
    part->set_name(p.name);
    part->set_role(p.role == core::ToolPartRole::kCutter ? v1::TOOL_PART_ROLE_CUTTER
                                                         : v1::TOOL_PART_ROLE_HOLDER);
    ToProto(p.X_FP, v1::FRAME_FLANGE, part->mutable_pose());
    part->set_mesh_file_name(FileName(p.mesh));
  }

  v1::Workpiece* workpiece = out->mutable_workpiece();
  workpiece->set_name(cell.workpiece.name);
  if (!cell.workpiece.name.empty()) {
    const core::Workpiece& w = cell.workpiece;
    ToProto(w.X_WP, v1::FRAME_WORLD, workpiece->mutable_pose());
    switch (w.shape) {
      case core::FixtureShape::kMesh:
        workpiece->set_shape(v1::FIXTURE_SHAPE_MESH);
        workpiece->set_mesh_file_name(FileName(w.mesh));
        break;
      case core::FixtureShape::kBox:
        workpiece->set_shape(v1::FIXTURE_SHAPE_BOX);
        ToProto(w.size, workpiece->mutable_box_size());
        break;
      case core::FixtureShape::kCylinder:
        workpiece->set_shape(v1::FIXTURE_SHAPE_CYLINDER);
        workpiece->set_radius_mm(w.radius * kMmPerM);
        workpiece->set_length_mm(w.length * kMmPerM);
        break;
      case core::FixtureShape::kSphere:
        workpiece->set_shape(v1::FIXTURE_SHAPE_SPHERE);
        workpiece->set_radius_mm(w.radius * kMmPerM);
        break;
    }
    int32_t triangles = 0;
    BodyBounds(prepared, "workpiece", workpiece->mutable_bounds(), &triangles);
    workpiece->set_triangle_count(triangles);
  }

  for (const core::Fixture& f : cell.fixtures) {
    v1::Fixture* fixture = out->add_fixtures();
    fixture->set_name(f.name);
    switch (f.shape) {
      case core::FixtureShape::kMesh:
        fixture->set_shape(v1::FIXTURE_SHAPE_MESH);
        fixture->set_mesh_file_name(FileName(f.mesh));
        break;
      case core::FixtureShape::kBox:
        fixture->set_shape(v1::FIXTURE_SHAPE_BOX);
        ToProto(f.size, fixture->mutable_box_size());
        break;
      case core::FixtureShape::kCylinder:
        fixture->set_shape(v1::FIXTURE_SHAPE_CYLINDER);
        fixture->set_radius_mm(f.radius * kMmPerM);
        fixture->set_length_mm(f.length * kMmPerM);
        break;
      case core::FixtureShape::kSphere:
        fixture->set_shape(v1::FIXTURE_SHAPE_SPHERE);
        fixture->set_radius_mm(f.radius * kMmPerM);
        break;
    }
    ToProto(f.X_WF, v1::FRAME_WORLD, fixture->mutable_pose());
    int32_t triangles = 0;
    BodyBounds(prepared, "fixture/" + f.name, fixture->mutable_bounds(), &triangles);
    fixture->set_triangle_count(triangles);
  }

  v1::Environment* environment = out->mutable_environment();
  if (!cell.environment.octomap.empty()) {
    environment->set_octomap_file_name(FileName(cell.environment.octomap));
    ToProto(cell.environment.X_WO, v1::FRAME_WORLD, environment->mutable_pose());
    for (const core::BodyInfo& body : prepared.world().bodies()) {
      if (body.kind == core::BodyKind::kEnvironment) {
        environment->set_occupied_leaf_count(body.triangles);
      }
    }
  }
  for (const core::AllowedCollision& pair : cell.allowed_collisions) {
    v1::AllowedCollision* allowed = out->add_allowed_collisions();
    allowed->set_body_a(pair.body_a);
    allowed->set_body_b(pair.body_b);
  }
  v1::ValidationThresholds* validation = out->mutable_validation();
  validation->set_wrist_singularity_deg(cell.validation.wrist_singularity * kDegPerRad);
  validation->set_shoulder_singularity_mm(cell.validation.shoulder_singularity * kMmPerM);
  validation->set_elbow_singularity_deg(cell.validation.elbow_singularity * kDegPerRad);
  validation->set_min_singular_value(cell.validation.min_singular_value);
  validation->set_clearance_mm(cell.validation.clearance * kMmPerM);
  validation->set_require_limits(cell.validation.require_limits);

  v1::MotionDefaults* motion = out->mutable_motion();
  const core::MotionOptions& m = cell.motion;
  motion->set_feed_mm_per_s(m.feed * kMmPerM);
  motion->set_tolerance_mm(m.tolerance * kMmPerM);
  motion->set_angular_tolerance_deg(m.angular_tolerance * kDegPerRad);
  motion->set_angular_feed_deg_per_s(m.angular_feed * kDegPerRad);
  motion->set_path_acceleration_mm_per_s2(m.path_acceleration * kMmPerM);
  motion->set_path_jerk_mm_per_s3(m.path_jerk * kMmPerM);
  motion->set_angular_acceleration_deg_per_s2(m.angular_acceleration * kDegPerRad);
  motion->set_angular_jerk_deg_per_s3(m.angular_jerk * kDegPerRad);
  motion->set_period_s(m.period);
  motion->set_adapt_feed(m.adapt_feed);

  for (const core::CellToolpath& t : cell.toolpaths) {
    v1::CellToolpath* toolpath = out->add_toolpaths();
    toolpath->set_name(t.name);
    const fs::path relative = fs::path(t.file).lexically_relative(cell.directory);
    const bool inside = !relative.empty() && *relative.begin() != "..";
    toolpath->set_path(inside ? relative.string() : FileName(t.file));
    toolpath->set_description(t.description);
  }
  for (const core::BodyInfo& body : prepared.world().bodies()) out->add_body_names(body.name);
  for (const std::string& warning : cell.warnings) out->add_warnings(warning);
}

void ToProto(const core::PreparedCell& cell, const std::string& cell_id,
             const core::Toolpath& toolpath, const core::PlanOutline& outline,
             const core::PlanJobSummary& summary, v1::PlanHeader* out) {
  out->set_cell_id(cell_id);
  out->set_toolpath_name(toolpath.source);
  ToProto(cell, out->mutable_joints());
  out->set_waypoint_count(outline.input_waypoints);
  out->set_move_count(outline.moves);
  out->set_repeated_pose_count(outline.repeated_poses);
  out->set_sample_count(static_cast<int64_t>(outline.samples));
  out->set_period_s(summary.options.period);
  out->set_duration_s(outline.duration);
  out->set_toolpath_frame(summary.frame == "workpiece" ? v1::TOOLPATH_FRAME_WORKPIECE
                                                       : v1::TOOLPATH_FRAME_BASE);
  out->set_feed_mm_per_s(summary.options.feed * kMmPerM);
  if (summary.options.feed_override) {
    out->set_feed_override_mm_per_s(*summary.options.feed_override * kMmPerM);
  }
  out->set_tolerance_mm(summary.options.tolerance * kMmPerM);
  out->set_angular_tolerance_deg(summary.options.angular_tolerance * kDegPerRad);
  out->set_adapt_feed(summary.options.adapt_feed);
  out->set_validate(summary.validated);
  out->set_as_programmed(summary.options.as_programmed);
  out->set_duration_is_lower_bound(!outline.exact);
}

void ToProto(const core::PreparedCell& cell, const core::PlanJobSummary& summary, int event_count,
             v1::PlanSummary* out) {
  ToProto(summary.trajectory, cell.cell().robot, out->mutable_trajectory());
  if (summary.validated) {
    ToProto(summary.validation, cell, summary.unchecked_pairs, out->mutable_validation());
    out->set_pass(summary.validation.pass);
  } else {
    // Unvalidated: the plan's own verdict, from its notes (an unreachable pose that no sample
    // hit still fails) as well as its samples.
    out->set_pass(core::PlanPasses(summary.trajectory, summary.notes));
  }
  out->set_corner_count(summary.trajectory.corner_count);
  out->set_plan_count(summary.plans);
  out->set_event_count(event_count);
  if (!cell.ik().analytic()) {
    v1::PlanNote* note = out->add_notes();
    note->set_kind(v1::PLAN_NOTE_KIND_INFO);
    note->set_waypoint(-1);
    note->set_message(absl::StrCat("IK ", cell.ik().reason()));
  }
  // The cell's warnings (default or estimated joint limits), once per plan.
  for (const std::string& warning : cell.cell().warnings) {
    v1::PlanNote* note = out->add_notes();
    note->set_kind(v1::PLAN_NOTE_KIND_INFO);
    note->set_waypoint(-1);
    note->set_warning(true);
    note->set_message(absl::StrCat("cell: ", warning));
  }
  for (const core::PlanNote& note : summary.notes) ToProto(note, out->add_notes());
}

void ToProto(const core::TcpSolution& solution, v1::IkSolution* out) {
  for (int j = 0; j < core::kDof; ++j) {
    out->add_joint_positions_deg(solution.solution.q[j] * kDegPerRad);
  }
  ToProto(solution.solution.configuration, out->mutable_configuration());
  out->set_within_limits(solution.within_limits);
  out->set_within_margins(solution.within_margins);
}

}  // namespace cellpath::server::convert
