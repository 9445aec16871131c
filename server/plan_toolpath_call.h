#pragma once
// One PlanToolpath call on gRPC's callback API. Its work is core::PlanJob, a step at a time
// on the server's Scheduler: the first task reads the toolpath and makes pass 1 (the
// header), each later task one block of samples (converted to chunk messages on the
// worker), and a step is posted only while fewer than kMaxQueuedChunks chunks wait to be
// written. gRPC writes one message at a time (serialized on its thread as the next step
// runs); a client that reads slowly slows its job, and a client that stops reading leaves
// the job parked between steps, holding its memory but no thread, until the monitor cancels
// the stream after the stall limit.

#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "cellpath/v1/trajectory_service.pb.h"
#include "core/cell/plan_job.h"
#include "core/toolpath/toolpath.h"
#include "server/server_call.h"

namespace cellpath::server {

class PlanToolpathCall final : public grpc::ServerWriteReactor<v1::PlanToolpathResponse>,
                               public ServerCall,
                               private core::PlanJobSink {
 public:
  /// Chunks of samples queued for writing (the one being written included) at most before
  /// the job waits.
  static constexpr int kMaxQueuedChunks = 3;

  static grpc::ServerWriteReactor<v1::PlanToolpathResponse>* Start(
      CallEnv* env, grpc::CallbackServerContext* context, const v1::PlanToolpathRequest* request);

 private:
  using Message = v1::PlanToolpathResponse;

  PlanToolpathCall(CallEnv* env, grpc::CallbackServerContext* context,
                   const v1::PlanToolpathRequest* request);

  // Tasks on a worker (ConvertOptions on a parser when the request has a mesh).
  void ConvertOptions();
  void Prepare(std::shared_ptr<const core::PreparedCell> cell);
  void RunStep();
  absl::StatusOr<core::Toolpath> LoadToolpath() const;

  // core::PlanJobSink, called by the job on the worker.
  absl::Status OnPlanned(const core::PlanOutline& outline,
                         const core::PlanJobSummary& summary) override;
  absl::Status OnSamples(size_t first, std::span<const core::JointSample> samples,
                         std::span<const core::Vector3> waypoint_positions,
                         std::span<const core::CornerSummary> corners) override;
  absl::Status OnEvents(std::span<const core::Event> events) override;
  absl::Status OnSummary(const core::PlanJobSummary& summary) override;
  // Queues a message for writing. CancelledError once the call is cancelled.
  absl::Status Queue(std::unique_ptr<Message> message, bool chunk);
  std::unique_ptr<Message> ChunkMessage();

  // gRPC's reactions.
  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;
  void OnLimit() override { OnCancel(); }

  // Moves the call on after any change: starts the next write, posts the next step,
  // finishes. Takes the lock; runs the gRPC operations after releasing it.
  void Advance();
  // The job's work ended with `status` (OK: the summary is queued).
  void WorkEnded(const absl::Status& status);
  bool Stalled(Clock::time_point now) override;

  const v1::PlanToolpathRequest* const request_;
  std::shared_ptr<const core::PreparedCell> cell_;
  std::optional<core::Toolpath> toolpath_;
  std::optional<absl::StatusOr<core::PlanJobOptions>> options_;
  std::unique_ptr<core::PlanJob> job_;
  int events_ = 0;  // events queued

  std::mutex mutex_;                                              // guards what follows
  std::deque<std::pair<std::unique_ptr<Message>, bool>> outbox_;  // message, is a chunk
  std::vector<std::unique_ptr<Message>> free_chunks_;             // written chunk messages
  std::unique_ptr<Message> writing_;                              // the message gRPC writes
  bool writing_chunk_ = false;
  Clock::time_point write_started_{};
  int queued_chunks_ = 0;  // in outbox_ or being written
  bool working_ = false;   // a task of the call is posted or running
  bool job_done_ = false;  // the summary is queued
  absl::Status failed_;    // the work failed: finish with this once idle
  bool finished_ = false;  // Finish was called
};

}  // namespace cellpath::server
