#include "server/trajectory_service.h"

#include <algorithm>
#include <filesystem>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/cell/plan_job.h"
#include "core/toolpath/toolpath_reader.h"
#include "server/convert/convert.h"
#include "server/plan_stream.h"
#include "server/request_log.h"
#include "server/status.h"

namespace cellpath::server {
namespace {

// Counts a running call for TrajectoryServiceImpl::active_calls().
class ActiveCall {
 public:
  explicit ActiveCall(std::atomic<int>* count) : count_(count) { ++*count_; }
  ~ActiveCall() { --*count_; }
  ActiveCall(const ActiveCall&) = delete;
  ActiveCall& operator=(const ActiveCall&) = delete;

 private:
  std::atomic<int>* count_;
};

// A status naming the request field it is about.
absl::Status InField(const absl::Status& status, const std::string& field) {
  return absl::Status(status.code(), absl::StrCat(field, ": ", status.message()));
}

}  // namespace

absl::StatusOr<core::Toolpath> TrajectoryServiceImpl::LoadToolpath(
    const core::PreparedCell& cell, const v1::PlanToolpathRequest& request,
    const core::Interrupt& interrupt) const {
  absl::StatusOr<core::ToolpathReadOptions> read =
      convert::ReadOptionsFromProto(request.options(), "options");
  if (!read.ok()) return read.status();
  read->interrupt = &interrupt;
  switch (request.toolpath_case()) {
    case v1::PlanToolpathRequest::kInlineToolpath: {
      const v1::InlineToolpath& toolpath = request.inline_toolpath();
      if (static_cast<size_t>(toolpath.waypoints_size()) > limits_.max_moves + 1) {
        return absl::ResourceExhaustedError(
            absl::StrCat("inline_toolpath.waypoints has ", toolpath.waypoints_size(),
                         " poses, more than the ", limits_.max_moves + 1, " this server allows"));
      }
      return convert::FromProto(toolpath, "inline_toolpath");
    }
    case v1::PlanToolpathRequest::kToolpathFile: {
      const v1::ToolpathFile& file = request.toolpath_file();
      const std::string name = std::filesystem::path(file.file_name()).filename().string();
      absl::StatusOr<core::ToolpathFormat> format =
          convert::FromProto(file.format(), name, "toolpath_file");
      if (!format.ok()) return format.status();
      return core::ParseToolpath(file.content(), *format, name.empty() ? "toolpath" : name, *read);
    }
    case v1::PlanToolpathRequest::kCellToolpathName: {
      std::vector<std::string> names;
      for (const core::CellToolpath& t : cell.cell().toolpaths) {
        if (t.name != request.cell_toolpath_name()) {
          names.push_back(t.name);
          continue;
        }
        absl::StatusOr<core::ToolpathFormat> format = core::ToolpathFormatFromPath(t.file);
        if (!format.ok()) return InField(format.status(), "cell_toolpath_name");
        return core::ReadToolpath(t.file, *format, *read);
      }
      return absl::NotFoundError(
          absl::StrCat("cell_toolpath_name '", request.cell_toolpath_name().substr(0, 100),
                       "' is not a "
                       "toolpath of cell '",
                       request.cell_id(),
                       "' (it has: ", names.empty() ? "none" : absl::StrJoin(names, ", "), ")"));
    }
    case v1::PlanToolpathRequest::kToolpathPath: {
      absl::StatusOr<std::string> path =
          cells_->ResolveCellPath(cell, request.toolpath_path(), "toolpath_path");
      if (!path.ok()) return path.status();
      absl::StatusOr<core::ToolpathFormat> format = core::ToolpathFormatFromPath(*path);
      if (!format.ok()) return InField(format.status(), "toolpath_path");
      return core::ReadToolpath(*path, *format, *read);
    }
    case v1::PlanToolpathRequest::TOOLPATH_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError(
      "toolpath is not set: give inline_toolpath, toolpath_file, cell_toolpath_name or "
      "toolpath_path");
}

grpc::Status TrajectoryServiceImpl::PlanToolpath(
    grpc::ServerContext* context, const v1::PlanToolpathRequest* request,
    grpc::ServerWriter<v1::PlanToolpathResponse>* writer) {
  const ActiveCall active(&active_);
  RequestLog log("PlanToolpath");
  log.set_cell(request->cell_id());
  return log.Finish(GuardHandler("PlanToolpath", [&] {
    const core::Interrupt interrupt = MakeInterrupt(context, limits_);
    absl::StatusOr<std::shared_ptr<const core::PreparedCell>> cell =
        cells_->Get(request->cell_id(), &interrupt);
    if (!cell.ok()) return ToGrpcStatus(cell.status());
    absl::StatusOr<core::Toolpath> toolpath = LoadToolpath(**cell, *request, interrupt);
    if (!toolpath.ok()) return ToGrpcStatus(toolpath.status());
    log.set_moves(std::max<int64_t>(0, static_cast<int64_t>(toolpath->waypoints.size()) - 1));
    absl::StatusOr<core::PlanJobOptions> options = convert::FromProto(
        request->options(), request->toolpath_case() == v1::PlanToolpathRequest::kInlineToolpath,
        "options", {cells_->mesh_sandbox(), &interrupt});
    if (!options.ok()) return ToGrpcStatus(options.status());
    options->max_waypoints = limits_.max_moves + 1;
    options->max_samples = limits_.max_planned_samples;
    PlanStream sink(**cell, request->cell_id(), *toolpath, writer);
    const absl::Status status = core::RunPlanJob(**cell, *toolpath, *options, interrupt, &sink);
    log.set_samples(static_cast<int64_t>(sink.samples()));
    return ToGrpcStatus(status);
  }));
}

grpc::Status TrajectoryServiceImpl::ValidateTrajectory(
    grpc::ServerContext* context, grpc::ServerReader<v1::ValidateTrajectoryRequest>* reader,
    v1::ValidateTrajectoryResponse* response) {
  const ActiveCall active(&active_);
  RequestLog log("ValidateTrajectory");
  return log.Finish(GuardHandler("ValidateTrajectory", [&] {
    const core::Interrupt interrupt = MakeInterrupt(context, limits_);
    v1::ValidateTrajectoryRequest message;
    if (!reader->Read(&message)) {
      if (context->IsCancelled()) return ToGrpcStatus(interrupt.Check("upload"));
      return ToGrpcStatus(
          absl::InvalidArgumentError("the stream is empty: the first message must carry settings"));
    }
    if (!message.has_settings()) {
      return ToGrpcStatus(
          absl::InvalidArgumentError("the first message must carry settings, not samples"));
    }
    const v1::ValidateTrajectorySettings settings = message.settings();
    log.set_cell(settings.cell_id());
    absl::StatusOr<std::shared_ptr<const core::PreparedCell>> cell =
        cells_->Get(settings.cell_id(), &interrupt);
    if (!cell.ok()) return ToGrpcStatus(cell.status());
    core::WorkpieceOverride workpiece;
    if (settings.has_workpiece()) {
      absl::StatusOr<core::WorkpieceOverride> converted = convert::FromProto(
          settings.workpiece(), "settings.workpiece", {cells_->mesh_sandbox(), &interrupt});
      if (!converted.ok()) return ToGrpcStatus(converted.status());
      workpiece = std::move(*converted);
    }
    if (settings.max_event_count() < 0) {
      return ToGrpcStatus(absl::InvalidArgumentError(
          absl::StrCat("settings.max_event_count must be >= 0, got ", settings.max_event_count())));
    }
    const int max_events = settings.max_event_count() == 0
                               ? limits_.max_events
                               : std::min(settings.max_event_count(), limits_.max_events);

    core::JointTrajectory trajectory;
    convert::JointSampleLayout layout;
    int index = 1;
    while (reader->Read(&message)) {
      if (!message.has_sample_chunk()) {
        return ToGrpcStatus(absl::InvalidArgumentError(absl::StrCat(
            "message ", index, " must carry a sample_chunk (settings only come first)")));
      }
      if (trajectory.samples.size() +
              static_cast<size_t>(std::max(0, message.sample_chunk().sample_count())) >
          limits_.max_samples) {
        return ToGrpcStatus(absl::ResourceExhaustedError(
            absl::StrCat("the trajectory has more than the ", limits_.max_samples,
                         " samples this server allows")));
      }
      if (absl::Status s = convert::AppendFromProto(message.sample_chunk(), &layout, &trajectory);
          !s.ok()) {
        return ToGrpcStatus(s);
      }
      if (absl::Status s = interrupt.Check("upload"); !s.ok()) return ToGrpcStatus(s);
      ++index;
    }
    // Read() also ends when the call is cancelled or its deadline passes: that is no
    // complete trajectory.
    if (absl::Status s = interrupt.Check("upload"); !s.ok()) return ToGrpcStatus(s);
    log.set_samples(static_cast<int64_t>(trajectory.samples.size()));
    absl::StatusOr<core::ValidationReport> report =
        core::RunValidationJob(**cell, &trajectory, workpiece, limits_.max_samples, interrupt);
    if (!report.ok()) return ToGrpcStatus(report.status());
    response->set_cell_id(settings.cell_id());
    response->set_sample_count(static_cast<int64_t>(trajectory.samples.size()));
    const size_t listed = std::min(report->events.size(), static_cast<size_t>(max_events));
    for (size_t i = 0; i < listed; ++i) {
      convert::ToProto(report->events[i], (*cell)->cell().robot, response->add_events());
    }
    response->set_omitted_event_count(static_cast<int32_t>(report->events.size() - listed));
    convert::ToProto(report->summary, **cell, (*cell)->UncheckedPairs(),
                     response->mutable_summary());
    return grpc::Status::OK;
  }));
}

}  // namespace cellpath::server
