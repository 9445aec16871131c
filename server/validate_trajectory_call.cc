#include "server/validate_trajectory_call.h"

#include <algorithm>
#include <exception>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/status.h"

namespace cellpath::server {
namespace {

// What a validation holds [bytes]: a block of samples and the few after it, a chunk being
// converted, the events it lists (accounted when the call is admitted).
constexpr std::size_t kValidationBytes = std::size_t{8} << 20;

}  // namespace

grpc::ServerReadReactor<v1::ValidateTrajectoryRequest>* ValidateTrajectoryCall::Start(
    CallEnv* env, grpc::CallbackServerContext* context, v1::ValidateTrajectoryResponse* response) {
  auto* call = new ValidateTrajectoryCall(env, context, response);
  if (absl::Status admitted = call->Admit(kValidationBytes); !admitted.ok()) {
    call->FinishOnce(ToGrpcStatus(admitted));
    return call;
  }
  call->Watch();
  call->ReadNext();
  return call;
}

void ValidateTrajectoryCall::ReadNext() {
  {
    const std::lock_guard lock(mutex_);
    if (finished_) return;
    reading_ = true;
    read_started_ = Clock::now();
  }
  StartRead(&message_);
}

void ValidateTrajectoryCall::OnReadDone(bool ok) {
  {
    const std::lock_guard lock(mutex_);
    reading_ = false;
    if (finished_) return;
    working_ = true;
  }
  if (!ok) {
    // The client closed its side, or the call ended (cancelled, deadline): only the first
    // is a complete trajectory.
    Post(/*urgent=*/false, [this] {
      if (cancelled()) return WorkEnded(CancelStatus());
      WorkEnded(GuardWork("ValidateTrajectory", [this] { return Complete(); }));
    });
    return;
  }
  auto task = [this] {
    const bool settings = index_ == 0;
    const absl::Status status = GuardWork(
        "ValidateTrajectory", [&] { return settings ? HandleSettings() : HandleChunk(); });
    ++index_;
    WorkEnded(status);
    if (!status.ok()) return;
    if (!settings) return ReadNext();
    // The samples are read once the cell is there (the wait holds no thread).
    Ref();
    WaitForCell(settings_.cell_id(), [this](CellCache::Result cell) {
      CellReady(std::move(cell));
      Unref();
    });
  };
  // Settings with a mesh wait for its sandboxed parse on a parser thread.
  const bool parse = index_ == 0 && message_.has_settings() &&
                     message_.settings().has_workpiece() &&
                     message_.settings().workpiece().has_mesh();
  if (parse) {
    PostParse(std::move(task));
  } else {
    Post(/*urgent=*/false, std::move(task));
  }
}

absl::Status ValidateTrajectoryCall::HandleSettings() {
  if (!message_.has_settings()) {
    return absl::InvalidArgumentError("the first message must carry settings, not samples");
  }
  settings_ = message_.settings();
  log_.set_cell(settings_.cell_id());
  if (settings_.has_workpiece()) {
    absl::StatusOr<core::WorkpieceOverride> converted = convert::FromProto(
        settings_.workpiece(), "settings.workpiece", {env_->mesh_sandbox, &interrupt_});
    if (!converted.ok()) return converted.status();
    workpiece_ = std::move(*converted);
  }
  if (settings_.max_event_count() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("settings.max_event_count must be >= 0, got ", settings_.max_event_count()));
  }
  max_events_ = settings_.max_event_count() == 0
                    ? env_->limits.max_events
                    : std::min(settings_.max_event_count(), env_->limits.max_events);
  return absl::OkStatus();
}

void ValidateTrajectoryCall::CellReady(CellCache::Result cell) {
  if (!cell.ok()) return WorkEnded(cell.status());
  cell_ = std::move(*cell);
  ReadNext();
}

absl::Status ValidateTrajectoryCall::HandleChunk() {
  if (!message_.has_sample_chunk()) {
    return absl::InvalidArgumentError(
        absl::StrCat("message ", index_, " must carry a sample_chunk (settings only come first)"));
  }
  const v1::JointSampleChunk& chunk = message_.sample_chunk();
  const size_t first = job_ != nullptr ? job_->sample_count() : 0;
  if (first + static_cast<size_t>(std::max(0, chunk.sample_count())) > env_->limits.max_samples) {
    return absl::ResourceExhaustedError(absl::StrCat("the trajectory has more than the ",
                                                     env_->limits.max_samples,
                                                     " samples this server allows"));
  }
  piece_.samples.clear();
  piece_.origins.clear();
  if (absl::Status s = convert::AppendFromProto(chunk, first, &layout_, &piece_); !s.ok()) return s;
  for (size_t i = 0; i < piece_.samples.size(); ++i) {
    piece_.samples[i].source_index = piece_.origins[i].move;
    piece_.samples[i].source_line = piece_.origins[i].source_line;
  }
  if (job_ == nullptr) {
    absl::StatusOr<std::unique_ptr<core::ValidationJob>> job =
        core::ValidationJob::Start(*cell_, layout_.velocities, layout_.accelerations, workpiece_,
                                   env_->limits.max_samples, interrupt_);
    if (!job.ok()) return job.status();
    job_ = std::move(*job);
  }
  if (absl::Status s = job_->Add(piece_.samples); !s.ok()) return s;
  if (absl::Status s = interrupt_.Check("upload"); !s.ok()) return s;
  const size_t kept = events_.size();
  job_->TakeEvents(&events_);
  if (events_.size() > static_cast<size_t>(max_events_)) {
    omitted_events_ += static_cast<std::int64_t>(events_.size()) - max_events_;
    events_.resize(static_cast<size_t>(std::max<size_t>(kept, static_cast<size_t>(max_events_))));
  }
  return absl::OkStatus();
}

absl::Status ValidateTrajectoryCall::Complete() {
  if (index_ == 0) {
    return absl::InvalidArgumentError("the stream is empty: the first message must carry settings");
  }
  if (cell_ == nullptr) return absl::InternalError("the stream ended before its cell loaded");
  if (job_ == nullptr) return absl::InvalidArgumentError("the trajectory has no samples");
  log_.set_samples(static_cast<int64_t>(job_->sample_count()));
  absl::StatusOr<core::ValidationSummary> summary = job_->Finish(&events_);
  if (!summary.ok()) return summary.status();
  if (events_.size() > static_cast<size_t>(max_events_)) {
    omitted_events_ += static_cast<std::int64_t>(events_.size()) - max_events_;
    events_.resize(static_cast<size_t>(max_events_));
  }
  response_->set_cell_id(settings_.cell_id());
  response_->set_sample_count(static_cast<int64_t>(job_->sample_count()));
  for (const core::Event& e : events_) {
    convert::ToProto(e, cell_->cell().robot, response_->add_events());
  }
  response_->set_omitted_event_count(static_cast<int32_t>(omitted_events_));
  convert::ToProto(*summary, *cell_, cell_->UncheckedPairs(), response_->mutable_summary());
  for (const std::string& warning : cell_->cell().warnings) response_->add_cell_warnings(warning);
  FinishOnce(grpc::Status::OK);
  return absl::OkStatus();
}

void ValidateTrajectoryCall::WorkEnded(const absl::Status& status) {
  {
    const std::lock_guard lock(mutex_);
    working_ = false;
  }
  // No read is outstanding while a task runs: the call can finish now.
  if (!status.ok()) FinishOnce(ToGrpcStatus(cancelled() ? CancelStatus() : status));
}

void ValidateTrajectoryCall::FinishOnce(const grpc::Status& status) {
  {
    const std::lock_guard lock(mutex_);
    if (finished_) return;
    finished_ = true;
  }
  Finish(log_.Finish(status));
}

void ValidateTrajectoryCall::OnCancel() {
  Cancel();
  StopWaitingForCell();
  bool idle;
  {
    const std::lock_guard lock(mutex_);
    // A task stops at its next interrupt check, an outstanding read comes back failed:
    // either finishes the call. Else (waiting for the cell) it finishes now.
    idle = !working_ && !reading_;
  }
  if (idle) FinishOnce(ToGrpcStatus(CancelStatus()));
}

void ValidateTrajectoryCall::OnDone() { Done(); }

bool ValidateTrajectoryCall::Stalled(Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  return reading_ && now - read_started_ > std::chrono::duration<double>(env_->limits.stall_s);
}

}  // namespace cellpath::server
