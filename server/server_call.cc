#include "server/server_call.h"

#include <algorithm>
#include <vector>

#include "absl/strings/str_format.h"

namespace cellpath::server {
namespace {

using Clock = core::Interrupt::Clock;

Clock::time_point After(double seconds) {
  return Clock::now() +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

// The client's deadline as a steady-clock time, capped at `cap`. gRPC's deadline is a
// system_clock time, far in the future when the client set none.
Clock::time_point CallDeadline(const grpc::CallbackServerContext& context, Clock::time_point cap) {
  const auto client = context.deadline();
  const auto system_now = std::chrono::system_clock::now();
  if (client >= system_now + std::chrono::hours(24 * 365)) return cap;
  return std::min(cap,
                  Clock::now() + std::chrono::duration_cast<Clock::duration>(client - system_now));
}

}  // namespace

core::Interrupt CallInterrupt(Clock::time_point deadline, const std::atomic<bool>* cancelled,
                              const std::atomic<bool>* stopping) {
  return core::Interrupt(deadline, [cancelled, stopping] {
    return cancelled->load(std::memory_order_relaxed) || stopping->load(std::memory_order_relaxed);
  });
}

ServerCall::ServerCall(CallEnv* env, grpc::CallbackServerContext* context, const char* method)
    : env_(env),
      context_(context),
      client_(ClientAddress(context->peer())),
      log_(method),
      // The client's deadline; the server's limit is the monitor's (Monitor), so that a
      // call it stops says which limit it was.
      interrupt_(CallInterrupt(CallDeadline(*context, Clock::time_point::max()), &cancelled_,
                               &env->stopping)),
      limit_(After(env->limits.max_request_s)) {
  env_->calls.fetch_add(1);
}

ServerCall::~ServerCall() = default;

void ServerCall::Done() {
  Unwatch();
  ticket_.Release();
  env_->calls.fetch_sub(1);
  Unref();  // gRPC's; the last reference (a wait for a cell, a task) may outlive it
}

void ServerCall::Cancel(const absl::Status& reason) {
  {
    const std::lock_guard lock(reason_mutex_);
    if (reason_.ok() && !reason.ok()) reason_ = reason;
  }
  cancelled_.store(true, std::memory_order_relaxed);
}

absl::Status ServerCall::CancelStatus() const {
  {
    const std::lock_guard lock(reason_mutex_);
    if (!reason_.ok()) return reason_;
  }
  if (Clock::now() >= interrupt_.deadline()) {
    return absl::DeadlineExceededError("the deadline passed before the request finished");
  }
  if (env_->stopping.load()) return absl::UnavailableError("the server is shutting down");
  return absl::CancelledError("the request was cancelled");
}

void ServerCall::Monitor(Clock::time_point now) {
  if (now >= limit_ && !cancelled()) {
    Cancel(absl::DeadlineExceededError(absl::StrFormat(
        "the request ran for the server's limit of %g s (cellpathd --max-request-s)",
        env_->limits.max_request_s)));
    OnLimit();
    return;
  }
  // Still watched a second past the limit: the call waits on its client (a read or a write
  // outstanding), which only gRPC can end.
  if (!limit_forced_ && now >= limit_ + std::chrono::seconds(1)) {
    limit_forced_ = true;
    context_->TryCancel();
    return;
  }
  // A stream waiting on its client, cancelled or not: only gRPC can end the operation.
  if (!stall_cancelled_ && Stalled(now)) {
    stall_cancelled_ = true;
    Cancel(absl::CancelledError(
        absl::StrFormat("the stream made no progress for %g s: the client neither read nor sent "
                        "(cellpathd --stall-s)",
                        env_->limits.stall_s)));
    context_->TryCancel();
  }
}

absl::Status ServerCall::Admit(std::size_t bytes) {
  if (env_->authenticator != nullptr) {
    if (absl::Status s = Authorize(*context_, *env_->authenticator); !s.ok()) return s;
  }
  absl::StatusOr<Admission::Ticket> ticket = env_->admission->Admit(client_, bytes);
  if (!ticket.ok()) return ticket.status();
  ticket_ = std::move(*ticket);
  return absl::OkStatus();
}

void ServerCall::Post(bool urgent, std::function<void()> task) {
  // The reference goes with the task, run or dropped (a scheduler that stops drops it).
  Ref();
  std::shared_ptr<ServerCall> hold(this, [](ServerCall* call) { call->Unref(); });
  env_->scheduler->Post(client_, ticket_.order(), urgent,
                        [hold = std::move(hold), task = std::move(task)] { task(); });
}

void ServerCall::PostParse(std::function<void()> task) {
  Ref();
  std::shared_ptr<ServerCall> hold(this, [](ServerCall* call) { call->Unref(); });
  env_->parsers->Post(client_, ticket_.order(), false,
                      [hold = std::move(hold), task = std::move(task)] { task(); });
}

void ServerCall::WaitForCell(const std::string& cell_id, CellCache::Callback done) {
  cell_wait_.store(env_->cells->Acquire(cell_id, std::move(done)));
}

void ServerCall::StopWaitingForCell() { env_->cells->Abandon(cell_wait_.exchange(0)); }

void ServerCall::Watch() {
  if (env_->monitor == nullptr || watched_) return;
  watched_ = true;
  env_->monitor->Add(this);
}

void ServerCall::Unwatch() {
  if (!watched_) return;
  watched_ = false;
  if (env_->monitor != nullptr) env_->monitor->Remove(this);
}

CallMonitor::CallMonitor() : thread_([this] { Loop(); }) {}

CallMonitor::~CallMonitor() {
  {
    const std::lock_guard lock(mutex_);
    stopped_ = true;
  }
  wake_.notify_all();
  thread_.join();
  for (ServerCall* call : calls_) call->Unref();
}

void CallMonitor::Add(ServerCall* call) {
  call->Ref();
  const std::lock_guard lock(mutex_);
  calls_.insert(call);
}

void CallMonitor::Remove(ServerCall* call) {
  bool found;
  {
    const std::lock_guard lock(mutex_);
    found = calls_.erase(call) > 0;
  }
  if (found) call->Unref();
}

void CallMonitor::Loop() {
  std::vector<ServerCall*> calls;
  std::unique_lock lock(mutex_);
  while (!stopped_) {
    wake_.wait_for(lock, std::chrono::milliseconds(100));
    if (stopped_) break;
    calls.assign(calls_.begin(), calls_.end());
    for (ServerCall* call : calls) call->Ref();
    lock.unlock();
    const Clock::time_point now = Clock::now();
    for (ServerCall* call : calls) {
      call->Monitor(now);
      call->Unref();
    }
    lock.lock();
  }
}

}  // namespace cellpath::server
