#pragma once
// A unary call of cellpathd on gRPC's callback API: admitted, then (once its cell, if it
// names one, is loaded: CellCache::Acquire, holding no thread while it waits) its body runs
// on a worker of the server's Scheduler, ahead of the client's long jobs. A cancellation or
// deadline finishes the call at once while it waits; a running body stops at its next
// interrupt check.

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <grpcpp/grpcpp.h>

#include "server/server_call.h"

namespace cellpath::server {

class UnaryCall final : public grpc::ServerUnaryReactor, public ServerCall {
 public:
  /// The work of the call, on a worker: `cell` is the named cell (null when the call names
  /// none), `interrupt` the call's.
  using Body = std::function<grpc::Status(const std::shared_ptr<const core::PreparedCell>& cell,
                                          const core::Interrupt& interrupt, RequestLog* log)>;

  /// Starts the call; `cell_id` unset: the call needs no cell.
  static grpc::ServerUnaryReactor* Start(CallEnv* env, grpc::CallbackServerContext* context,
                                         const char* method,
                                         const std::optional<std::string>& cell_id, Body body);

 private:
  UnaryCall(CallEnv* env, grpc::CallbackServerContext* context, const char* method, Body body)
      : ServerCall(env, context, method), body_(std::move(body)) {}

  void Run(std::shared_ptr<const core::PreparedCell> cell);
  // Finishes the call with `status` unless it already finished.
  void FinishOnce(const grpc::Status& status);
  void OnCancel() override;
  void OnDone() override;
  void OnLimit() override { OnCancel(); }
  bool Stalled(Clock::time_point) override { return false; }

  Body body_;
  std::mutex mutex_;
  bool running_ = false;   // guarded by mutex_
  bool finished_ = false;  // guarded by mutex_
};

}  // namespace cellpath::server
