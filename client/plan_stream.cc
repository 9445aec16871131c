#include "client/plan_stream.h"

#include <signal.h>
#include <unistd.h>
#include <algorithm>

#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

#include "client/rpc.h"

namespace cellpath::client {
namespace {

// A one-line progress bar on stderr, redrawn at most 10 times a second.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled && isatty(STDERR_FILENO) == 1) {}
  ~ProgressBar() { Clear(); }

  // `total` a lower bound (at_least): the bar stops short of full until the end.
  void Update(const std::string& label, int64_t done, int64_t total, bool at_least = false) {
    if (!enabled_ || total <= 0) return;
    if (at_least) total = std::max(total, done + 1);
    const auto now = std::chrono::steady_clock::now();
    if (drawn_ && done < total && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    drawn_ = true;
    constexpr int kWidth = 30;
    const double fraction = std::min(1.0, static_cast<double>(done) / static_cast<double>(total));
    const int filled = static_cast<int>(fraction * kWidth);
    std::string bar(static_cast<size_t>(filled), '=');
    bar.resize(kWidth, ' ');
    std::fprintf(stderr, "\r%s [%s] %3.0f%% %lld/%s%lld samples", label.c_str(), bar.c_str(),
                 fraction * 100, static_cast<long long>(done), at_least ? ">" : "",
                 static_cast<long long>(total));
    std::fflush(stderr);
  }

  void Clear() {
    if (!drawn_) return;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    drawn_ = false;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_;
};

volatile std::sig_atomic_t g_sigint = 0;

extern "C" void OnSigint(int) { g_sigint = 1; }

// While alive (and enabled), SIGINT cancels `context`; the previous handler comes back once it
// fired or at the end, so a second Ctrl-C ends the process.
class SigintCanceller {
 public:
  SigintCanceller(bool enabled, grpc::ClientContext* context) {
    if (!enabled) return;
    g_sigint = 0;
    struct sigaction action = {};
    action.sa_handler = OnSigint;
    sigemptyset(&action.sa_mask);
    if (sigaction(SIGINT, &action, &previous_) != 0) return;
    installed_ = true;
    watcher_ = std::thread([this, context] {
      std::unique_lock lock(mutex_);
      while (!done_) {
        if (g_sigint != 0) {
          fired_.store(true);
          sigaction(SIGINT, &previous_, nullptr);
          context->TryCancel();
          return;
        }
        wake_.wait_for(lock, std::chrono::milliseconds(20));
      }
    });
  }
  ~SigintCanceller() { Stop(); }
  SigintCanceller(const SigintCanceller&) = delete;
  SigintCanceller& operator=(const SigintCanceller&) = delete;

  // Ends the watch; true when SIGINT cancelled the call.
  bool Stop() {
    if (!installed_) return false;
    {
      const std::lock_guard lock(mutex_);
      done_ = true;
    }
    wake_.notify_all();
    if (watcher_.joinable()) watcher_.join();
    if (!fired_.load()) sigaction(SIGINT, &previous_, nullptr);
    installed_ = false;
    return fired_.load();
  }

 private:
  bool installed_ = false;
  struct sigaction previous_ = {};
  std::thread watcher_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool done_ = false;
  std::atomic<bool> fired_{false};
};

// How a stream that did not complete stopped (StreamEnd::stopped_by).
std::string StoppedBy(const grpc::Status& status, bool interrupted) {
  if (interrupted) return "interrupt";
  switch (status.error_code()) {
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "deadline";
    case grpc::StatusCode::CANCELLED:
      return "cancelled";
    case grpc::StatusCode::UNAVAILABLE:
      return "connection_lost";
    default:
      return "error";
  }
}

}  // namespace

std::string SampleChunkError(const v1::SampleChunk& chunk) {
  const int64_t n = chunk.sample_count();
  if (n < 0) return "sample_chunk.sample_count is negative";
  struct Column {
    const char* name;
    int size, width;
  };
  for (const Column& c : {
           Column{"times_s", chunk.times_s_size(), 1},
           Column{"joint_positions_deg", chunk.joint_positions_deg_size(), 6},
           Column{"joint_velocities_deg_per_s", chunk.joint_velocities_deg_per_s_size(), 6},
           Column{"joint_accelerations_deg_per_s2", chunk.joint_accelerations_deg_per_s2_size(), 6},
           Column{"tcp_positions_mm", chunk.tcp_positions_mm_size(), 3},
           Column{"tool_axes", chunk.tool_axes_size(), 3},
           Column{"tcp_orientations", chunk.tcp_orientations_size(), 4},
           Column{"feeds_mm_per_s", chunk.feeds_mm_per_s_size(), 1},
           Column{"deviations_mm", chunk.deviations_mm_size(), 1},
           Column{"moves", chunk.moves_size(), 1},
           Column{"source_lines", chunk.source_lines_size(), 1},
           Column{"corner_indices", chunk.corner_indices_size(), 1},
           Column{"configurations", chunk.configurations_size(), 3},
           Column{"status_flags", chunk.status_flags_size(), 1},
       }) {
    if (c.size != n * c.width) {
      return "sample_chunk." + std::string(c.name) + " has " + std::to_string(c.size) +
             " elements, not " + std::to_string(n * c.width) + " for " + std::to_string(n) +
             " samples";
    }
  }
  return "";
}

grpc::Status RunPlanCall(const std::shared_ptr<grpc::Channel>& channel, const PlanCall& call,
                         PlanResult* result) {
  auto stub = v1::TrajectoryService::NewStub(channel);
  grpc::ClientContext context;
  if (call.timeout) context.set_deadline(std::chrono::system_clock::now() + *call.timeout);
  std::unique_ptr<grpc::ClientReader<v1::PlanToolpathResponse>> reader =
      stub->PlanToolpath(&context, call.request);
  SigintCanceller sigint(call.cancel_on_sigint, &context);
  ProgressBar progress(call.progress);
  result->end = StreamEnd{};
  // Every return below goes through here: how the stream ended, for the partial outputs.
  const auto finish = [&](grpc::Status status) {
    const bool interrupted = sigint.Stop();
    StreamEnd& end = result->end;
    end.complete = status.ok();
    if (!status.ok()) {
      end.stopped_by = StoppedBy(status, interrupted);
      end.status_code = StatusCodeName(status.error_code());
      end.status_message = interrupted ? "interrupted by SIGINT (Ctrl-C)" : status.error_message();
      if (interrupted) status = grpc::Status(grpc::StatusCode::CANCELLED, end.status_message);
    }
    return status;
  };
  v1::PlanToolpathResponse response;
  int64_t received = 0;
  google::protobuf::RepeatedPtrField<v1::CornerSummary> corners;
  while (reader->Read(&response)) {
    switch (response.content_case()) {
      case v1::PlanToolpathResponse::kHeader:
        result->header = response.header();
        result->has_header = true;
        break;
      case v1::PlanToolpathResponse::kSampleChunk:
        if (std::string error = SampleChunkError(response.sample_chunk()); !error.empty()) {
          context.TryCancel();
          reader->Finish();
          return finish(grpc::Status(
              grpc::StatusCode::INTERNAL,
              "the server sent a malformed chunk at sample " +
                  std::to_string(response.sample_chunk().first_sample_index()) + ": " + error));
        }
        received += response.sample_chunk().sample_count();
        result->end.samples = received;
        if (const int n = response.sample_chunk().sample_count(); n > 0) {
          result->end.last_t_s = response.sample_chunk().times_s(n - 1);
        }
        for (const v1::Position& p : response.sample_chunk().waypoint_positions()) {
          result->waypoint_positions.push_back(p);
        }
        corners.MergeFrom(response.sample_chunk().corners());
        if (call.on_samples) call.on_samples(result->header, response.sample_chunk());
        progress.Update(result->header.toolpath_name(), received, result->header.sample_count(),
                        result->header.duration_is_lower_bound());
        break;
      case v1::PlanToolpathResponse::kEvent:
        result->events.push_back(response.event());
        break;
      case v1::PlanToolpathResponse::kSummary:
        result->summary = response.summary();
        result->summary.mutable_trajectory()->mutable_corners()->MergeFrom(corners);
        result->has_summary = true;
        break;
      case v1::PlanToolpathResponse::CONTENT_NOT_SET:
        break;
    }
  }
  progress.Clear();
  grpc::Status status = reader->Finish();
  if (status.ok() && (!result->has_header || !result->has_summary)) {
    return finish(grpc::Status(grpc::StatusCode::INTERNAL,
                               "the server's plan stream ended without its header or summary"));
  }
  return finish(status);
}

}  // namespace cellpath::client
