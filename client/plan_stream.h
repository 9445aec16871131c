#pragma once
// One PlanToolpath call: reads the stream (header, sample chunks, events, summary), hands
// the samples to a callback as they arrive and shows progress on stderr.

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <grpcpp/grpcpp.h>

#include "cellpath/v1/trajectory_service.grpc.pb.h"
#include "client/report.h"

namespace cellpath::client {

struct PlanCall {
  v1::PlanToolpathRequest request;
  std::optional<std::chrono::milliseconds> timeout;  ///< the call's deadline; unset: none
  bool progress = false;  ///< draw a progress bar on stderr (only when it is a terminal)
  /// Cancel the call on SIGINT (Ctrl-C) while it runs: the stream ends CANCELLED with
  /// PlanResult::end.stopped_by "interrupt". A second SIGINT ends the process as usual.
  bool cancel_on_sigint = false;
  /// Called with every chunk of samples, in order; may be empty.
  std::function<void(const v1::PlanHeader&, const v1::SampleChunk&)> on_samples;
};

/// "" when every column of `chunk` has sample_count × its width elements (SampleChunk's
/// layout), else what is wrong, naming the field.
std::string SampleChunkError(const v1::SampleChunk& chunk);

/// Runs the call on `channel` (a chunk that fails SampleChunkError ends it with INTERNAL); *result
/// gets the header, the events and the summary, and result->end how the stream ended (complete
/// only with the summary and an OK status).
grpc::Status RunPlanCall(const std::shared_ptr<grpc::Channel>& channel, const PlanCall& call,
                         PlanResult* result);

}  // namespace cellpath::client
