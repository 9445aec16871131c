#pragma once
// The PlanToolpath response stream: a core::PlanJobSink that writes a job's results as
// PlanToolpathResponse messages (header, sample chunks, events, summary, in that order).

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/support/sync_stream.h>

#include "cellpath/v1/trajectory_service.pb.h"
#include "core/cell/plan_job.h"
#include "server/convert/convert.h"

namespace cellpath::server {

/// Writes a job's results on a writer thread of its own, so that the conversion of samples
/// to messages, their serialization and the transport overlap with planning and sampling on
/// the job's thread. The job's thread only copies each chunk of samples into a free slot
/// (kSlots of them: the memory in flight is bounded, and a slow client slows the job instead
/// of growing a queue) and builds the few other messages itself. Samples carry their moves'
/// sources, so the writer converts them without the plan, which the job releases as it goes.
///
/// OnSummary returns once every message is written. A failed write (the client went away)
/// makes the next call return CancelledError. The destructor drops what is not written yet
/// (the job stopped with an error) and joins the writer, so the gRPC writer is not used after
/// the handler returns.
class PlanStream final : public core::PlanJobSink {
 public:
  /// Chunks of samples in flight between the job and the writer.
  static constexpr int kSlots = 3;

  PlanStream(const core::PreparedCell& cell, const std::string& cell_id,
             const core::Toolpath& toolpath,
             grpc::ServerWriterInterface<v1::PlanToolpathResponse>* writer);
  ~PlanStream() override;
  PlanStream(const PlanStream&) = delete;
  PlanStream& operator=(const PlanStream&) = delete;

  absl::Status OnPlanned(const core::PlanOutline& outline,
                         const core::PlanJobSummary& summary) override;
  absl::Status OnSamples(size_t first, std::span<const core::JointSample> samples,
                         std::span<const core::Vector3> waypoint_positions,
                         std::span<const core::CornerSummary> corners) override;
  absl::Status OnEvents(std::span<const core::Event> events) override;
  absl::Status OnSummary(const core::PlanJobSummary& summary) override;

  /// Samples the header announced.
  size_t samples() const { return samples_; }

 private:
  // A message to write, or a chunk of samples to convert and write.
  struct Item {
    bool is_chunk = false;
    size_t first = 0;
    std::vector<core::JointSample> samples;
    std::vector<core::Vector3> waypoint_positions;
    std::vector<core::CornerSummary> corners;
    v1::PlanToolpathResponse message;
  };

  absl::Status Push(std::unique_ptr<Item> item);
  void WriteLoop();

  const core::PreparedCell& cell_;
  const std::string& cell_id_;
  const core::Toolpath& toolpath_;
  grpc::ServerWriterInterface<v1::PlanToolpathResponse>* writer_;
  size_t samples_ = 0;
  int events_ = 0;

  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::unique_ptr<Item>> pending_;  // guarded by mutex_
  std::vector<std::unique_ptr<Item>> free_;    // chunk slots not in use; guarded by mutex_
  int slots_ = 0;                              // chunk slots made; guarded by mutex_
  bool writing_ = false;                       // the writer holds an item; guarded by mutex_
  bool closed_ = false;                        // no more items; guarded by mutex_
  bool failed_ = false;                        // a write failed; guarded by mutex_
  std::thread thread_;
};

}  // namespace cellpath::server
