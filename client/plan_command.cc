// cellpath plan / validate: one PlanToolpath call, the summary table, the events, and the
// files asked for (--out CSV, --json report, --plot SVG/HTML); `validate --trajectory`
// sends an existing joint trajectory to ValidateTrajectory instead.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "client/commands.h"
#include "client/flags.h"
#include "client/joint_trajectory_reader.h"
#include "client/plan_stream.h"
#include "client/plot.h"
#include "client/plot_samples.h"
#include "client/report.h"
#include "client/rpc.h"
#include "client/trajectory_csv.h"
#include "proto/joint_sample_chunks.h"

namespace cellpath::client {
namespace {

constexpr char kPlanUsage[] =
    "usage: cellpath plan|validate --cell ID --toolpath FILE [--format pose_csv|gcode|apt_cl]\n"
    "           [--out traj.csv] [--json [report.json]] [--plot plot.svg|plot.html]\n"
    "           [--feed MM_PER_S] [--tolerance MM] [--angular-tolerance DEG] [--period S]\n"
    "           [--as-programmed] [--adapt-feed] [--frame base|workpiece] [--rapid-feed MM_PER_S]\n"
    "           [--arc-tolerance MM] [--unit mm|in] [--timeout S] [--server ADDR]\n"
    "           [--rotary-axes B:table:0,1,0/C:table:0,0,1]  (posted G-code's machine axes)\n"
    "           [--abc-angles]  (G-code A B C are the paper's tool angles alpha beta gamma)\n"
    "           [--apt-circle-sense cw|ccw]  (APT CIRCLE: cw as NX writes it, ccw as PTC Creo)\n"
    "       cellpath plan|validate --cell ID --cell-toolpath NAME [same options]\n"
    "       cellpath validate --cell ID --trajectory traj.csv [--json [FILE]] [--server ADDR]\n";

// Largest toolpath file the client sends [bytes]; the server has its own, lower limit.
constexpr std::uintmax_t kMaxSendBytes = std::uintmax_t{256} << 20;

bool ReadFile(const std::string& path, std::string* content, std::string* error) {
  namespace fs = std::filesystem;
  std::error_code code;
  const fs::file_status status = fs::status(path, code);
  if (!fs::exists(status)) {
    *error = path + ": file not found";
    return false;
  }
  if (!fs::is_regular_file(status)) {
    *error = path + ": is not a regular file";
    return false;
  }
  const std::uintmax_t size = fs::file_size(path, code);
  if (!code && size > kMaxSendBytes) {
    *error = path + ": is " + std::to_string(size) + " bytes, more than the client sends (" +
             std::to_string(kMaxSendBytes) + ")";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": cannot open";
    return false;
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  *content = buffer.str();
  return true;
}

}  // namespace

std::string CellIdFromFlag(const std::string& value) {
  // A cell folder path (cells/paper, ./cells/paper/) names the cell by its folder name.
  std::filesystem::path path(value);
  while (path.has_parent_path() && path.filename().empty()) path = path.parent_path();
  if (value.find('/') != std::string::npos) return path.filename().string();
  return value;
}

namespace {

void PrintHeader(const v1::PlanHeader& h) {
  std::printf("cell              %s\n", h.cell_id().c_str());
  std::printf("toolpath          %s (%s)\n", h.toolpath_name().c_str(),
              MovesText(h.waypoint_count(), h.move_count(), h.repeated_pose_count()).c_str());
}

void PrintSummary(const PlanResult& result) {
  const v1::PlanHeader& h = result.header;
  const v1::TrajectorySummary& s = result.summary.trajectory();
  std::printf("cycle time        %.3f s (%lld samples at %.1f ms)\n", s.cycle_time_s(),
              static_cast<long long>(s.sample_count()), h.period_s() * 1e3);
  std::printf("  at the feeds    %.3f s programmed (length over feed, no ramps)%s\n",
              s.programmed_cycle_time_s(),
              h.as_programmed() ? "; the paper's plan as programmed: limits not held" : "");
  std::printf("corners           %d (tolerance %.3f mm, %.3f deg)\n", s.corners_size(),
              h.tolerance_mm(), h.angular_tolerance_deg());
  if (s.corners_size() > 0) {
    // A dense CAM program has a corner per move: beyond kAllCorners, the table shows the
    // kShownCorners nearest their tolerance (the worst first to go), in path order.
    constexpr int kAllCorners = 30, kShownCorners = 10;
    std::vector<int> shown(static_cast<size_t>(s.corners_size()));
    for (int i = 0; i < s.corners_size(); ++i) shown[static_cast<size_t>(i)] = i;
    if (s.corners_size() > kAllCorners) {
      const auto ratio = [&](int i) {
        const v1::CornerSummary& c = s.corners(i);
        return c.tolerance_mm() > 0 ? c.deviation_mm() / c.tolerance_mm() : 0.0;
      };
      std::stable_sort(shown.begin(), shown.end(),
                       [&](int a, int b) { return ratio(a) > ratio(b); });
      shown.resize(kShownCorners);
      std::sort(shown.begin(), shown.end());
    }
    std::printf("  %8s %6s %10s %12s %12s %14s %12s  %s\n", "waypoint", "line", "T_C [ms]",
                "Eq.17 [ms]", "Eq.16 [mm]", "deviation [mm]", "axis [deg]", "");
    for (int i : shown) {
      const v1::CornerSummary& c = s.corners(i);
      std::printf("  %8d %6d %10.2f %12.2f %12.4f %14.4f %12.4f  %s\n", c.waypoint(),
                  c.source_line(), c.duration_s() * 1e3, c.duration_eq17_s() * 1e3, c.estimate_mm(),
                  c.deviation_mm(), c.angular_deviation_deg(),
                  c.within_tolerance() ? "ok" : "OVER TOLERANCE");
    }
    if (static_cast<int>(shown.size()) < s.corners_size()) {
      int over = 0;
      for (const v1::CornerSummary& c : s.corners()) over += c.within_tolerance() ? 0 : 1;
      std::printf(
          "  (%zu of %d corners shown, those nearest their tolerance; %d over it; "
          "--json lists all)\n",
          shown.size(), s.corners_size(), over);
    }
  }
  std::printf("straight sections deviation %.3g mm\n", s.straight_deviation_mm());
  std::printf("joint  peak speed [deg/s]  limit [deg/s]  ratio   peak accel [deg/s^2]\n");
  int j = 1;
  for (const v1::JointPeaks& p : s.joint_peaks()) {
    const double ratio = p.velocity_limit_deg_per_s() > 0
                             ? p.peak_velocity_deg_per_s() / p.velocity_limit_deg_per_s()
                             : 0.0;
    std::printf("  j%d %-6s %12.2f %14.2f %7.3f %16.1f\n", j++, p.joint_name().c_str(),
                p.peak_velocity_deg_per_s(), p.velocity_limit_deg_per_s(), ratio,
                p.peak_acceleration_deg_per_s2());
  }
  if (s.singular_sample_count() || s.unreachable_sample_count() || s.configuration_change_count()) {
    std::printf("singular samples %d, unreachable %d, configuration changes %d\n",
                s.singular_sample_count(), s.unreachable_sample_count(),
                s.configuration_change_count());
  }
  for (const v1::PlanNote& note : result.summary.notes()) {
    std::printf("%s: %s\n", note.warning() ? "warning" : "note", note.message().c_str());
  }
}

std::string KindName(v1::EventKind kind) {
  std::string name = v1::EventKind_Name(kind);
  const std::string prefix = "EVENT_KIND_";
  if (name.rfind(prefix, 0) == 0) name = name.substr(prefix.size());
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name;
}

void PrintValidation(const v1::ValidationSummary& v, const std::vector<v1::Event>& events) {
  std::printf("verdict           %s (%d errors, %d warnings)\n", v.pass() ? "PASS" : "FAIL",
              v.error_count(), v.warning_count());
  // Unreachable samples do not follow the path: stated apart, in the same line.
  if (v.unreachable_sample_count() > 0) {
    std::printf(
        "max deviation     %.4f mm over reachable samples, tool axis %.4f deg; %d unreachable "
        "samples up to %.4f mm off the path\n",
        v.max_deviation_mm(), v.max_angular_deviation_deg(), v.unreachable_sample_count(),
        v.max_unreachable_deviation_mm());
  } else {
    std::printf("max deviation     %.4f mm, tool axis %.4f deg\n", v.max_deviation_mm(),
                v.max_angular_deviation_deg());
  }
  // Each group exact within its horizon; beyond it only the bound is known.
  for (const auto& [c, what] : {std::pair{&v.clearance(), "min clearance     "},
                                std::pair{&v.self_clearance(), "robot's own pairs "}}) {
    if (!c->has_at_least_mm()) {
      std::printf("%snot checked\n", what);
    } else if (c->exact() && c->has_min_mm()) {
      std::printf("%s%.3f mm (%s - %s) at the samples\n", what, c->min_mm(), c->body_a().c_str(),
                  c->body_b().c_str());
    } else {
      std::printf("%s>= %.3f mm at the samples (measured exactly only within %.3f mm)\n", what,
                  c->at_least_mm(), std::max(c->horizon_mm(), v.clearance_margin_mm()));
    }
  }
  if (v.joint_ratios_size() > 0) {
    std::printf("joint   position  velocity  accel    jerk   (worst ratio to limit)\n");
    for (const v1::JointRatios& r : v.joint_ratios()) {
      std::printf("  %-9s %6.3f   %6.3f   %6.3f   %6.3f\n", r.joint_name().c_str(),
                  r.position_ratio(), r.velocity_ratio(), r.acceleration_ratio(), r.jerk_ratio());
    }
  }
  for (const std::string& pair : v.unchecked_pairs()) {
    std::printf("note: %s touch in every sampled pose (mesh overlap): not checked\n", pair.c_str());
  }
  if (events.empty()) {
    std::printf("events            none\n");
    return;
  }
  std::printf("events\n  %-8s %-21s %6s %6s %9s  %s\n", "severity", "kind", "move", "line", "t [s]",
              "what");
  for (const v1::Event& e : events) {
    std::printf("  %-8s %-21s %6d %6d %9.3f  %s\n",
                e.severity() == v1::SEVERITY_ERROR ? "error" : "warning",
                KindName(e.kind()).c_str(), e.move(), e.source_line(), e.t_start_s(),
                e.message().c_str());
  }
}

PlotData MakePlotData(const PlanResult& result, PlotSampleReducer* samples) {
  PlotData data;
  const v1::PlanHeader& h = result.header;
  data.title = h.cell_id() + " / " + h.toolpath_name();
  for (int j = 0; j < h.joints_size() && j < kPlotJoints; ++j) {
    data.joint_names.push_back(h.joints(j).name());
    data.velocity_limits_deg_per_s[j] = h.joints(j).limits().velocity_deg_per_s();
    data.acceleration_limits_deg_per_s2[j] = h.joints(j).limits().acceleration_deg_per_s2();
  }
  for (const v1::Position& p : result.waypoint_positions) {
    data.commanded_points_mm.push_back({p.x_mm(), p.y_mm(), p.z_mm()});
  }
  data.tolerance_mm = h.tolerance_mm();
  data.sample_count = samples->seen();
  data.samples = samples->Finish();
  for (const v1::Event& e : result.events) {
    data.events.push_back(
        PlotEvent{KindName(e.kind()), e.severity() == v1::SEVERITY_ERROR ? "error" : "warning",
                  e.t_start_s(), e.t_end_s(), e.move(), e.source_line(), e.message()});
  }
  for (const v1::PlanNote& note : result.summary.notes()) {
    if (note.warning()) data.warnings.push_back(note.message());
  }
  return data;
}

bool WriteText(const std::string& path, const std::string& text, std::string* error) {
  if (path == "-") {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return true;
  }
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) {
    *error = "cannot write " + path;
    return false;
  }
  return true;
}

// --rotary-axes LETTER:table|head:X,Y,Z[/LETTER:...]: the rotary axes of the machine a
// G-code program was posted for, from the machine frame outward (e.g. a Haas UMC-750:
// B:table:0,1,0/C:table:0,0,1).
std::string ParseRotaryAxes(const std::string& text, v1::MachineKinematics* machine) {
  std::stringstream axes(text);
  std::string axis;
  while (std::getline(axes, axis, '/')) {
    const size_t first = axis.find(':'), second = axis.find(':', first + 1);
    if (first == std::string::npos || second == std::string::npos) {
      return "--rotary-axes: '" + axis + "' is not LETTER:table|head:X,Y,Z";
    }
    v1::RotaryAxis* out = machine->add_rotary_axes();
    out->set_letter(axis.substr(0, first));
    const std::string carrier = axis.substr(first + 1, second - first - 1);
    if (carrier == "table") {
      out->set_carrier(v1::ROTARY_AXIS_CARRIER_TABLE);
    } else if (carrier == "head") {
      out->set_carrier(v1::ROTARY_AXIS_CARRIER_HEAD);
    } else {
      return "--rotary-axes: carrier must be table or head, got '" + carrier + "'";
    }
    std::stringstream vector(axis.substr(second + 1));
    std::string component;
    double xyz[3];
    int n = 0;
    while (std::getline(vector, component, ',')) {
      char* end = nullptr;
      if (n == 3) return "--rotary-axes: '" + axis + "' has more than three direction numbers";
      xyz[n] = std::strtod(component.c_str(), &end);
      if (component.empty() || *end != '\0' || !std::isfinite(xyz[n])) {
        return "--rotary-axes: direction number '" + component + "' is not a number";
      }
      ++n;
    }
    if (n != 3) return "--rotary-axes: '" + axis + "' needs three direction numbers";
    out->mutable_direction()->set_i(xyz[0]);
    out->mutable_direction()->set_j(xyz[1]);
    out->mutable_direction()->set_k(xyz[2]);
  }
  return machine->rotary_axes_size() > 0 ? "" : "--rotary-axes: no axes given";
}

int ValidateTrajectoryFile(const Flags& flags, const std::string& cell_id) {
  // The file is read a chunk at a time while the call streams it (Write waits while the
  // server is behind), so the client holds one chunk whatever the file's length. Its header
  // is checked before connecting; a bad row further on cancels the call.
  std::string error;
  JointTrajectoryCsvReader reader;
  if (!reader.Open(flags.Get("--trajectory"), &error)) return Fail(error);
  constexpr int kChunk = 1000;
  v1::ValidateTrajectoryRequest chunk;
  if (!reader.Read(kChunk, chunk.mutable_sample_chunk(), &error)) return Fail(error);
  int connect_exit = kExitUnreachable;
  auto channel = Connect(flags, std::chrono::milliseconds(3000), &error, &connect_exit);
  if (!channel) return Fail(error, connect_exit);
  auto stub = v1::TrajectoryService::NewStub(channel);
  grpc::ClientContext context;
  v1::ValidateTrajectoryResponse response;
  auto writer = stub->ValidateTrajectory(&context, &response);
  v1::ValidateTrajectoryRequest request;
  request.mutable_settings()->set_cell_id(cell_id);
  bool open = writer->Write(request);
  bool read = true;
  while (open && chunk.sample_chunk().sample_count() > 0) {
    open = writer->Write(chunk);
    if (!open) break;
    read = reader.Read(kChunk, chunk.mutable_sample_chunk(), &error);
    if (!read) break;
  }
  if (!read) {
    context.TryCancel();
    writer->Finish();
    return Fail(error);
  }
  writer->WritesDone();
  const grpc::Status status = writer->Finish();
  if (!status.ok()) {
    return Fail(
        grpc::Status(status.error_code(), NameFlags(status.error_message(), PlanFieldFlags())));
  }
  const bool json_stdout = flags.switches.count("--json") > 0;
  if (!json_stdout) {
    std::printf("cell              %s\n", response.cell_id().c_str());
    std::printf("trajectory        %s (%lld samples)\n", flags.Get("--trajectory").c_str(),
                static_cast<long long>(response.sample_count()));
    for (const std::string& warning : response.cell_warnings()) {
      std::printf("warning: cell: %s\n", warning.c_str());
    }
    PrintValidation(response.summary(), {response.events().begin(), response.events().end()});
    if (response.omitted_event_count() > 0) {
      std::printf("(%d more events not listed)\n", response.omitted_event_count());
    }
  }
  if (flags.Has("--json")) {
    const std::string path = json_stdout ? "-" : flags.Get("--json");
    if (!WriteText(path, ValidateReportJson(response), &error)) return Fail(error);
    if (!json_stdout) std::printf("wrote %s\n", path.c_str());
  }
  return response.summary().pass() ? kExitPass : kExitViolation;
}

}  // namespace

int RunPlan(int argc, char** argv, bool validate) {
  FlagSpec spec;
  spec.values = {
      "--rotary-axes", "--cell",   "--toolpath",   "--cell-toolpath",   "--format",
      "--out",         "--plot",   "--feed",       "--tolerance",       "--angular-tolerance",
      "--period",      "--frame",  "--rapid-feed", "--arc-tolerance",   "--unit",
      "--timeout",     "--server", "--trajectory", "--apt-circle-sense"};
  spec.switches = {"--adapt-feed", "--as-programmed", "--abc-angles"};
  spec.optional_values = {"--json"};
  Flags flags;
  if (std::string error = ParseFlags(argc, argv, 2, spec, &flags); !error.empty()) {
    std::cerr << kPlanUsage;
    return Fail(error);
  }
  if (!flags.Has("--cell")) {
    std::cerr << kPlanUsage;
    return Fail("--cell is required");
  }
  const std::string cell_id = CellIdFromFlag(flags.Get("--cell"));
  if (flags.Has("--trajectory")) {
    if (!validate) return Fail("--trajectory is for `cellpath validate`");
    if (flags.Has("--toolpath") || flags.Has("--cell-toolpath")) {
      return Fail("give either --trajectory or a toolpath, not both");
    }
    for (const char* flag : {"--out", "--plot", "--feed", "--tolerance", "--period"}) {
      if (flags.Has(flag)) return Fail(std::string(flag) + " is for toolpaths, not --trajectory");
    }
    return ValidateTrajectoryFile(flags, cell_id);
  }
  if (flags.Has("--toolpath") == flags.Has("--cell-toolpath")) {
    std::cerr << kPlanUsage;
    return Fail("give one of --toolpath FILE or --cell-toolpath NAME");
  }

  PlanCall call;
  v1::PlanToolpathRequest& request = call.request;
  request.set_cell_id(cell_id);
  std::string error;
  if (flags.Has("--toolpath")) {
    const std::string path = flags.Get("--toolpath");
    v1::ToolpathFile* file = request.mutable_toolpath_file();
    if (!ReadFile(path, file->mutable_content(), &error)) return Fail(error);
    file->set_file_name(std::filesystem::path(path).filename().string());
    if (flags.Has("--format")) {
      const std::string format = flags.Get("--format");
      if (format == "pose_csv") {
        file->set_format(v1::TOOLPATH_FORMAT_POSE_CSV);
      } else if (format == "gcode") {
        file->set_format(v1::TOOLPATH_FORMAT_GCODE);
      } else if (format == "apt_cl") {
        file->set_format(v1::TOOLPATH_FORMAT_APT_CL);
      } else {
        return Fail("--format must be pose_csv, gcode or apt_cl, got '" + format + "'");
      }
    }
  } else {
    request.set_cell_toolpath_name(flags.Get("--cell-toolpath"));
  }
  v1::PlanOptions* options = request.mutable_options();
  options->set_validate(validate);
  struct NumberFlag {
    const char* name;
    void (v1::PlanOptions::*set)(double);
  };
  for (const NumberFlag& f :
       {NumberFlag{"--feed", &v1::PlanOptions::set_feed_override_mm_per_s},
        NumberFlag{"--tolerance", &v1::PlanOptions::set_tolerance_mm},
        NumberFlag{"--angular-tolerance", &v1::PlanOptions::set_angular_tolerance_deg},
        NumberFlag{"--period", &v1::PlanOptions::set_period_s},
        NumberFlag{"--rapid-feed", &v1::PlanOptions::set_rapid_feed_mm_per_s},
        NumberFlag{"--arc-tolerance", &v1::PlanOptions::set_arc_tolerance_mm}}) {
    std::optional<double> value;
    if (error = PositiveNumber(flags, f.name, false, &value); !error.empty()) return Fail(error);
    if (value) (options->*f.set)(*value);
  }
  if (flags.Has("--adapt-feed")) options->set_adapt_feed(true);
  if (flags.Has("--as-programmed")) options->set_as_programmed(true);
  if (flags.Has("--frame")) {
    const std::string frame = flags.Get("--frame");
    if (frame == "base") {
      options->set_toolpath_frame(v1::TOOLPATH_FRAME_BASE);
    } else if (frame == "workpiece") {
      options->set_toolpath_frame(v1::TOOLPATH_FRAME_WORKPIECE);
    } else {
      return Fail("--frame must be base or workpiece, got '" + frame + "'");
    }
  }
  if (flags.Has("--unit")) {
    const std::string unit = flags.Get("--unit");
    if (unit == "mm") {
      options->set_toolpath_length_unit(v1::LENGTH_UNIT_MM);
    } else if (unit == "in") {
      options->set_toolpath_length_unit(v1::LENGTH_UNIT_IN);
    } else {
      return Fail("--unit must be mm or in, got '" + unit + "'");
    }
  }
  if (flags.Has("--apt-circle-sense")) {
    const std::string sense = flags.Get("--apt-circle-sense");
    if (sense == "cw") {
      options->set_apt_circle_sense(v1::APT_CIRCLE_SENSE_CLOCKWISE);
    } else if (sense == "ccw") {
      options->set_apt_circle_sense(v1::APT_CIRCLE_SENSE_COUNTERCLOCKWISE);
    } else {
      return Fail("--apt-circle-sense must be cw (NX) or ccw (PTC Creo), got '" + sense + "'");
    }
  }
  if (flags.Has("--abc-angles")) {
    if (flags.Has("--rotary-axes")) {
      return Fail("--abc-angles and --rotary-axes say two things about A B C; give one");
    }
    options->set_abc_angles(true);
  }
  if (flags.Has("--rotary-axes")) {
    if (error = ParseRotaryAxes(flags.Get("--rotary-axes"), options->mutable_machine());
        !error.empty()) {
      return Fail(error);
    }
  }
  std::optional<double> timeout_s;
  if (error = PositiveNumber(flags, "--timeout", false, &timeout_s); !error.empty()) {
    return Fail(error);
  }
  if (timeout_s) {
    call.timeout = std::chrono::milliseconds(static_cast<int64_t>(std::ceil(*timeout_s * 1e3)));
  }
  call.progress = true;
  call.cancel_on_sigint = true;

  // Samples go to the CSV as they arrive; the plot keeps a bounded selection of them.
  const bool want_plot = flags.Has("--plot");
  std::unique_ptr<TrajectoryCsvWriter> csv;
  if (flags.Has("--out")) {
    csv = std::make_unique<TrajectoryCsvWriter>(flags.Get("--out"));
    if (!csv->ok()) return Fail("cannot write " + flags.Get("--out"));
  }
  PlotSampleReducer plot_samples;
  call.on_samples = [&](const v1::PlanHeader&, const v1::SampleChunk& chunk) {
    if (csv) csv->Write(chunk);
    if (want_plot) plot_samples.AddChunk(chunk);
  };

  int connect_exit = kExitUnreachable;
  auto channel = Connect(flags, std::chrono::milliseconds(3000), &error, &connect_exit);
  if (!channel) return Fail(error, connect_exit);
  PlanResult result;
  grpc::Status status = RunPlanCall(channel, call, &result);
  if (!status.ok()) {
    // The server names its API fields; the user typed flags.
    status = grpc::Status(status.error_code(), NameFlags(status.error_message(), PlanFieldFlags()));
    if (result.end.stopped_by != "interrupt") result.end.status_message = status.error_message();
    // What was written stays, marked incomplete: the CSV's footer, and the report of what
    // arrived when the stream had begun.
    const std::string why = IncompleteSentence(result.end);
    if (csv) {
      csv->WriteFooter("incomplete: " + why);
      csv->Close();
      if (result.has_header) {
        std::fprintf(stderr, "cellpath: %s is incomplete: %s\n", flags.Get("--out").c_str(),
                     why.c_str());
      }
    }
    if (flags.Has("--json") && result.has_header) {
      const bool to_stdout = flags.switches.count("--json") > 0;
      const std::string path = to_stdout ? "-" : flags.Get("--json");
      if (WriteText(path, PlanReportJson(result), &error) && !to_stdout) {
        std::fprintf(stderr, "cellpath: %s is incomplete (\"complete\": false)\n", path.c_str());
      }
    }
    const int code = Fail(status);
    return result.end.stopped_by == "interrupt" ? kExitInterrupted : code;
  }

  const bool json_stdout = flags.switches.count("--json") > 0;
  if (!json_stdout) {
    PrintHeader(result.header);
    PrintSummary(result);
    if (validate) PrintValidation(result.summary.validation(), result.events);
  }
  if (csv) {
    char footer[128];
    std::snprintf(footer, sizeof footer, "complete: %lld samples, the last at t_s %.6f",
                  result.end.samples, std::max(0.0, result.end.last_t_s));
    csv->WriteFooter(footer);
    if (!csv->Close()) return Fail("cannot write " + flags.Get("--out"));
    if (!json_stdout) std::printf("wrote %s\n", flags.Get("--out").c_str());
  }
  if (flags.Has("--json")) {
    const std::string path = json_stdout ? "-" : flags.Get("--json");
    if (!WriteText(path, PlanReportJson(result), &error)) return Fail(error);
    if (!json_stdout) std::printf("wrote %s\n", path.c_str());
  }
  if (want_plot) {
    const std::string path = flags.Get("--plot");
    const absl::Status written = WritePlot(MakePlotData(result, &plot_samples), path);
    if (!written.ok()) return Fail(std::string(written.message()));
    if (!json_stdout) std::printf("wrote %s\n", path.c_str());
  }

  // plan: a corner over its tolerance or an unreachable pose (by the samples or the
  // planner's notes) is a violation; validate: any error event as well.
  return PlanPassed(result) ? kExitPass : kExitViolation;
}

}  // namespace cellpath::client
