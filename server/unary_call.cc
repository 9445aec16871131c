#include "server/unary_call.h"

#include <utility>

#include "server/status.h"

namespace cellpath::server {

grpc::ServerUnaryReactor* UnaryCall::Start(CallEnv* env, grpc::CallbackServerContext* context,
                                           const char* method,
                                           const std::optional<std::string>& cell_id, Body body) {
  auto* call = new UnaryCall(env, context, method, std::move(body));
  if (cell_id) call->log_.set_cell(*cell_id);
  if (absl::Status admitted = call->Admit(0); !admitted.ok()) {
    call->FinishOnce(ToGrpcStatus(admitted));
    return call;
  }
  call->Watch();
  if (!cell_id) {
    call->Post(/*urgent=*/true, [call] { call->Run(nullptr); });
    return call;
  }
  call->Ref();
  call->WaitForCell(*cell_id, [call](CellCache::Result cell) {
    if (!cell.ok()) {
      call->FinishOnce(ToGrpcStatus(call->cancelled() ? call->CancelStatus() : cell.status()));
    } else {
      call->Post(/*urgent=*/true,
                 [call, cell = std::move(*cell)]() mutable { call->Run(std::move(cell)); });
    }
    call->Unref();
  });
  return call;
}

void UnaryCall::Run(std::shared_ptr<const core::PreparedCell> cell) {
  {
    const std::lock_guard lock(mutex_);
    if (finished_) return;
    running_ = true;
  }
  const grpc::Status status = GuardHandler(log_.method(), [&] {
    if (absl::Status s = interrupt_.Check("request"); !s.ok()) return ToGrpcStatus(s);
    return body_(cell, interrupt_, &log_);
  });
  cell.reset();  // before the answer: the cache may unload a cell nobody holds
  {
    const std::lock_guard lock(mutex_);
    running_ = false;
  }
  FinishOnce(status);
}

void UnaryCall::FinishOnce(const grpc::Status& status) {
  {
    const std::lock_guard lock(mutex_);
    if (finished_) return;
    finished_ = true;
  }
  Finish(log_.Finish(status));
}

void UnaryCall::OnCancel() {
  Cancel();
  StopWaitingForCell();
  bool idle;
  {
    const std::lock_guard lock(mutex_);
    idle = !running_;
  }
  if (idle) FinishOnce(ToGrpcStatus(CancelStatus()));
}

void UnaryCall::OnDone() { Done(); }

}  // namespace cellpath::server
