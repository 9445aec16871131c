#pragma once
// One ValidateTrajectory call on gRPC's callback API: the client streams settings, then
// chunks of joint samples. Each message is read only once the previous one is handled (on a
// worker of the server's Scheduler): a chunk is converted and validated block by block
// (core::ValidationJob), so the call holds a block of samples and the events it will list,
// not the trajectory, and a client that uploads faster than the server validates is held
// back by flow control. A client that stops sending leaves a read outstanding and no work;
// the monitor cancels it after the stall limit.

#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "cellpath/v1/trajectory_service.pb.h"
#include "core/cell/validation_job.h"
#include "server/convert/convert.h"
#include "server/server_call.h"

namespace cellpath::server {

class ValidateTrajectoryCall final : public grpc::ServerReadReactor<v1::ValidateTrajectoryRequest>,
                                     public ServerCall {
 public:
  static grpc::ServerReadReactor<v1::ValidateTrajectoryRequest>* Start(
      CallEnv* env, grpc::CallbackServerContext* context, v1::ValidateTrajectoryResponse* response);

 private:
  ValidateTrajectoryCall(CallEnv* env, grpc::CallbackServerContext* context,
                         v1::ValidateTrajectoryResponse* response)
      : ServerCall(env, context, "ValidateTrajectory"), response_(response) {}

  // Tasks on a worker.
  absl::Status HandleSettings();
  void CellReady(CellCache::Result cell);
  absl::Status HandleChunk();
  absl::Status Complete();

  void OnReadDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;
  void OnLimit() override { OnCancel(); }
  // Starts the next read (unless the call stopped).
  void ReadNext();
  // A task ended with `status` (OK: go on); finishes on an error.
  void WorkEnded(const absl::Status& status);
  void FinishOnce(const grpc::Status& status);
  bool Stalled(Clock::time_point now) override;

  v1::ValidateTrajectoryResponse* const response_;
  v1::ValidateTrajectoryRequest message_;  // the message being read
  v1::ValidateTrajectorySettings settings_;
  core::WorkpieceOverride workpiece_;
  std::shared_ptr<const core::PreparedCell> cell_;
  std::unique_ptr<core::ValidationJob> job_;
  convert::JointSampleLayout layout_;
  core::JointTrajectory piece_;  // one chunk's samples, reused
  std::vector<core::Event> events_;
  int max_events_ = 0;
  std::int64_t omitted_events_ = 0;
  int index_ = 0;  // messages handled

  std::mutex mutex_;  // guards what follows
  bool reading_ = false;
  Clock::time_point read_started_{};
  bool working_ = false;  // a task is posted or running
  bool finished_ = false;
};

}  // namespace cellpath::server
