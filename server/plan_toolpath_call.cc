#include "server/plan_toolpath_call.h"

#include <algorithm>
#include <exception>
#include <filesystem>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/toolpath/toolpath_reader.h"
#include "server/convert/convert.h"
#include "server/status.h"

namespace cellpath::server {
namespace {

// What a job holds besides its request and toolpath [bytes]: a few planning steps, a
// validation block, the chunks queued (accounted when the call is admitted).
constexpr std::size_t kJobBytes = std::size_t{8} << 20;

// A status naming the request field it is about.
absl::Status InField(const absl::Status& status, const std::string& field) {
  return absl::Status(status.code(), absl::StrCat(field, ": ", status.message()));
}

}  // namespace

grpc::ServerWriteReactor<v1::PlanToolpathResponse>* PlanToolpathCall::Start(
    CallEnv* env, grpc::CallbackServerContext* context, const v1::PlanToolpathRequest* request) {
  auto* call = new PlanToolpathCall(env, context, request);
  call->log_.set_cell(request->cell_id());
  if (absl::Status admitted = call->Admit(request->ByteSizeLong() + kJobBytes); !admitted.ok()) {
    call->WorkEnded(admitted);
    return call;
  }
  call->Watch();
  call->Ref();
  // Read from the request now: gRPC frees it once the call is done, which a cancelled call
  // may be before its cell has loaded.
  const bool has_mesh =
      request->options().has_workpiece() && request->options().workpiece().has_mesh();
  call->WaitForCell(request->cell_id(), [call, has_mesh](CellCache::Result cell) {
    if (!cell.ok()) {
      call->WorkEnded(cell.status());
    } else {
      bool start;
      {
        const std::lock_guard lock(call->mutex_);
        start = !call->finished_ && !call->cancelled();
        call->working_ = start;
      }
      if (start && has_mesh) {
        // The request's mesh is parsed in the sandbox, waited for on a parser thread.
        call->PostParse([call, cell = std::move(*cell)] {
          call->ConvertOptions();
          call->Post(/*urgent=*/false, [call, cell] { call->Prepare(cell); });
        });
      } else if (start) {
        call->Post(/*urgent=*/false, [call, cell = std::move(*cell)] { call->Prepare(cell); });
      } else {
        call->Advance();
      }
    }
    call->Unref();
  });
  return call;
}

PlanToolpathCall::PlanToolpathCall(CallEnv* env, grpc::CallbackServerContext* context,
                                   const v1::PlanToolpathRequest* request)
    : ServerCall(env, context, "PlanToolpath"), request_(request) {}

absl::StatusOr<core::Toolpath> PlanToolpathCall::LoadToolpath() const {
  const v1::PlanToolpathRequest& request = *request_;
  absl::StatusOr<core::ToolpathReadOptions> read =
      convert::ReadOptionsFromProto(request.options(), "options");
  if (!read.ok()) return read.status();
  read->interrupt = &interrupt_;
  const ServerLimits& limits = env_->limits;
  switch (request.toolpath_case()) {
    case v1::PlanToolpathRequest::kInlineToolpath: {
      const v1::InlineToolpath& toolpath = request.inline_toolpath();
      if (static_cast<size_t>(toolpath.waypoints_size()) > limits.max_moves + 1) {
        return absl::ResourceExhaustedError(
            absl::StrCat("inline_toolpath.waypoints has ", toolpath.waypoints_size(),
                         " poses, more than the ", limits.max_moves + 1, " this server allows"));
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
      for (const core::CellToolpath& t : cell_->cell().toolpaths) {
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
                       "' is not a toolpath of cell '", request.cell_id(),
                       "' (it has: ", names.empty() ? "none" : absl::StrJoin(names, ", "), ")"));
    }
    case v1::PlanToolpathRequest::kToolpathPath: {
      absl::StatusOr<std::string> path =
          env_->cells->ResolveCellPath(*cell_, request.toolpath_path(), "toolpath_path");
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

void PlanToolpathCall::ConvertOptions() {
  const absl::Status converted = GuardWork("PlanToolpath", [&]() -> absl::Status {
    options_ = convert::FromProto(
        request_->options(), request_->toolpath_case() == v1::PlanToolpathRequest::kInlineToolpath,
        "options", {env_->mesh_sandbox, &interrupt_});
    return absl::OkStatus();
  });
  if (!converted.ok()) options_ = converted;
}

void PlanToolpathCall::Prepare(std::shared_ptr<const core::PreparedCell> cell) {
  cell_ = std::move(cell);
  const absl::Status status = GuardWork("PlanToolpath", [&]() -> absl::Status {
    if (absl::Status s = interrupt_.Check("request"); !s.ok()) return s;
    absl::StatusOr<core::Toolpath> toolpath = LoadToolpath();
    if (!toolpath.ok()) return toolpath.status();
    toolpath_ = std::move(*toolpath);
    log_.set_moves(std::max<int64_t>(0, static_cast<int64_t>(toolpath_->waypoints.size()) - 1));
    if (absl::Status s = ticket_.Grow(
            static_cast<std::int64_t>(toolpath_->waypoints.capacity() * sizeof(core::Waypoint)));
        !s.ok()) {
      return s;
    }
    if (!options_) ConvertOptions();  // no mesh to parse
    absl::StatusOr<core::PlanJobOptions>& options = *options_;
    if (!options.ok()) return options.status();
    options->max_waypoints = env_->limits.max_moves + 1;
    options->max_samples = env_->limits.max_planned_samples;
    absl::StatusOr<std::unique_ptr<core::PlanJob>> job =
        core::PlanJob::Start(*cell_, *toolpath_, *options, interrupt_);
    if (!job.ok()) return job.status();
    {
      const std::lock_guard lock(mutex_);
      job_ = std::move(*job);
    }
    // One move count everywhere: the program's (input poses − 1, set above), and the planned
    // one beside it where repeated poses were dropped (the header's move_count).
    log_.set_planned_moves(job_->outline().moves);
    log_.set_dropped_poses(job_->outline().repeated_poses);
    return OnPlanned(job_->outline(), job_->summary());
  });
  WorkEnded(status);
}

void PlanToolpathCall::RunStep() {
  WorkEnded(GuardWork("PlanToolpath", [&] { return job_->Step(this); }));
}

void PlanToolpathCall::WorkEnded(const absl::Status& status) {
  {
    const std::lock_guard lock(mutex_);
    working_ = false;
    if (!status.ok() && failed_.ok()) {
      // A job stopped by the call's own cancellation finishes with the cancellation's reason.
      failed_ = cancelled() ? CancelStatus() : status;
    }
    if (status.ok() && job_ != nullptr && job_->done()) job_done_ = true;
  }
  Advance();
}

absl::Status PlanToolpathCall::OnPlanned(const core::PlanOutline& outline,
                                         const core::PlanJobSummary& summary) {
  auto message = std::make_unique<Message>();
  convert::ToProto(*cell_, request_->cell_id(), *toolpath_, outline, summary,
                   message->mutable_header());
  log_.set_samples(static_cast<int64_t>(outline.samples));
  return Queue(std::move(message), false);
}

std::unique_ptr<PlanToolpathCall::Message> PlanToolpathCall::ChunkMessage() {
  const std::lock_guard lock(mutex_);
  if (free_chunks_.empty()) return std::make_unique<Message>();
  std::unique_ptr<Message> message = std::move(free_chunks_.back());
  free_chunks_.pop_back();
  return message;
}

absl::Status PlanToolpathCall::OnSamples(size_t first, std::span<const core::JointSample> samples,
                                         std::span<const core::Vector3> waypoint_positions,
                                         std::span<const core::CornerSummary> corners) {
  std::unique_ptr<Message> message = ChunkMessage();  // a reused one keeps its capacity
  convert::ToProto(first, samples, waypoint_positions, corners, message->mutable_sample_chunk());
  return Queue(std::move(message), true);
}

absl::Status PlanToolpathCall::OnEvents(std::span<const core::Event> events) {
  for (const core::Event& e : events) {
    auto message = std::make_unique<Message>();
    convert::ToProto(e, cell_->cell().robot, message->mutable_event());
    if (absl::Status s = Queue(std::move(message), false); !s.ok()) return s;
    ++events_;
  }
  return absl::OkStatus();
}

absl::Status PlanToolpathCall::OnSummary(const core::PlanJobSummary& summary) {
  // The samples delivered (the header's count may have been a lower bound).
  log_.set_samples(static_cast<int64_t>(summary.trajectory.samples));
  auto message = std::make_unique<Message>();
  convert::ToProto(*cell_, summary, events_, message->mutable_summary());
  const core::PlanOutline& outline = job_->outline();
  message->mutable_summary()->set_move_count(std::max(0, outline.input_waypoints - 1));
  message->mutable_summary()->set_planned_move_count(outline.moves);

  return Queue(std::move(message), false);
}

absl::Status PlanToolpathCall::Queue(std::unique_ptr<Message> message, bool chunk) {
  if (cancelled()) return CancelStatus();
  {
    const std::lock_guard lock(mutex_);
    outbox_.emplace_back(std::move(message), chunk);
    if (chunk) ++queued_chunks_;
  }
  Advance();  // a write starts at once while the job goes on
  return absl::OkStatus();
}

void PlanToolpathCall::Advance() {
  const Message* write = nullptr;
  bool more = false, post = false;
  std::optional<grpc::Status> finish;
  {
    const std::lock_guard lock(mutex_);
    if (finished_) return;
    const bool stopped = cancelled() || !failed_.ok();
    if (stopped) {
      // Nothing more is written: the stream ends with the failure.
      for (auto& [message, chunk] : outbox_) {
        if (chunk) --queued_chunks_;
      }
      outbox_.clear();
    }
    if (writing_ == nullptr && !outbox_.empty()) {
      writing_ = std::move(outbox_.front().first);
      writing_chunk_ = outbox_.front().second;
      outbox_.pop_front();
      write_started_ = Clock::now();
      write = writing_.get();
      more = !outbox_.empty();
    } else if (writing_ == nullptr && !working_) {
      if (stopped) {
        finish = ToGrpcStatus(failed_.ok() ? CancelStatus() : failed_);
      } else if (job_done_) {
        finish = grpc::Status::OK;
      }
    }
    if (!stopped && job_ != nullptr && !job_done_ && !working_ &&
        queued_chunks_ < kMaxQueuedChunks) {
      working_ = true;
      post = true;
    }
    if (finish) finished_ = true;
  }
  if (write != nullptr) {
    // More queued behind it: gRPC may coalesce instead of flushing after each message.
    grpc::WriteOptions options;
    if (more) options.set_buffer_hint();
    StartWrite(write, options);
  }
  if (post) Post(/*urgent=*/false, [this] { RunStep(); });
  if (finish) Finish(log_.Finish(*finish));
}

void PlanToolpathCall::OnWriteDone(bool ok) {
  {
    const std::lock_guard lock(mutex_);
    if (writing_chunk_) {
      --queued_chunks_;
      free_chunks_.push_back(std::move(writing_));
    }
    writing_.reset();
  }
  if (!ok) Cancel();  // the stream is broken: the client went away or the call ended
  Advance();
}

void PlanToolpathCall::OnCancel() {
  Cancel();
  StopWaitingForCell();
  Advance();
}

void PlanToolpathCall::OnDone() { Done(); }

bool PlanToolpathCall::Stalled(Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  return writing_ != nullptr &&
         now - write_started_ > std::chrono::duration<double>(env_->limits.stall_s);
}

}  // namespace cellpath::server
