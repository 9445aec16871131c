#include "server/plan_stream.h"

#include <algorithm>
#include <utility>

namespace cellpath::server {

PlanStream::PlanStream(const core::PreparedCell& cell, const std::string& cell_id,
                       const core::Toolpath& toolpath,
                       grpc::ServerWriterInterface<v1::PlanToolpathResponse>* writer)
    : cell_(cell), cell_id_(cell_id), toolpath_(toolpath), writer_(writer) {}

PlanStream::~PlanStream() {
  {
    const std::lock_guard lock(mutex_);
    closed_ = true;
    pending_.clear();  // the job ended without a summary: what is left is not written
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

absl::Status PlanStream::OnPlanned(const core::PlanOutline& outline,
                                   const core::PlanJobSummary& summary) {
  auto item = std::make_unique<Item>();
  convert::ToProto(cell_, cell_id_, toolpath_, outline, summary, item->message.mutable_header());
  samples_ = outline.samples;
  thread_ = std::thread([this] { WriteLoop(); });
  return Push(std::move(item));
}

absl::Status PlanStream::OnSamples(size_t first, std::span<const core::JointSample> samples,
                                   std::span<const core::Vector3> waypoint_positions,
                                   std::span<const core::CornerSummary> corners) {
  std::unique_ptr<Item> slot;
  {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return failed_ || !free_.empty() || slots_ < kSlots; });
    if (failed_) return absl::CancelledError("the client closed the stream");
    if (free_.empty()) {
      slot = std::make_unique<Item>();
      slot->is_chunk = true;
      ++slots_;
    } else {
      slot = std::move(free_.back());
      free_.pop_back();
    }
  }
  slot->first = first;
  slot->samples.assign(samples.begin(), samples.end());  // keeps its capacity between chunks
  slot->waypoint_positions.assign(waypoint_positions.begin(), waypoint_positions.end());
  slot->corners.assign(corners.begin(), corners.end());
  return Push(std::move(slot));
}

absl::Status PlanStream::OnEvents(std::span<const core::Event> events) {
  for (const core::Event& e : events) {
    auto item = std::make_unique<Item>();
    convert::ToProto(e, cell_.cell().robot, item->message.mutable_event());
    if (absl::Status s = Push(std::move(item)); !s.ok()) return s;
    ++events_;
  }
  return absl::OkStatus();
}

absl::Status PlanStream::OnSummary(const core::PlanJobSummary& summary) {
  auto item = std::make_unique<Item>();
  convert::ToProto(cell_, summary, events_, item->message.mutable_summary());
  if (absl::Status s = Push(std::move(item)); !s.ok()) return s;
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return failed_ || (pending_.empty() && !writing_); });
  if (failed_) return absl::CancelledError("the client closed the stream");
  return absl::OkStatus();
}

absl::Status PlanStream::Push(std::unique_ptr<Item> item) {
  {
    const std::lock_guard lock(mutex_);
    if (failed_) return absl::CancelledError("the client closed the stream");
    pending_.push_back(std::move(item));
  }
  changed_.notify_all();
  return absl::OkStatus();
}

void PlanStream::WriteLoop() {
  v1::PlanToolpathResponse chunk_message;  // reused: a chunk after the first allocates nothing
  for (;;) {
    std::unique_ptr<Item> item;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return closed_ || !pending_.empty(); });
      if (pending_.empty()) return;  // closed
      item = std::move(pending_.front());
      pending_.pop_front();
      writing_ = true;
    }
    bool written;
    if (item->is_chunk) {
      convert::ToProto(item->first, item->samples, item->waypoint_positions, item->corners,
                       chunk_message.mutable_sample_chunk());
      // A hint that more follows: gRPC may coalesce chunks instead of flushing after each
      // one; the summary's write flushes.
      written = writer_->Write(chunk_message, grpc::WriteOptions().set_buffer_hint());
    } else {
      written = writer_->Write(item->message);
    }
    {
      const std::lock_guard lock(mutex_);
      writing_ = false;
      if (!written) {
        failed_ = true;
        pending_.clear();
      }
      if (item->is_chunk) free_.push_back(std::move(item));
    }
    changed_.notify_all();
    if (!written) return;
  }
}

}  // namespace cellpath::server
