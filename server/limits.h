#pragma once
// What one request may ask of the server, and its deadline and cancellation as core sees them.

#include <cstddef>

#include <grpcpp/server_context.h>

#include "core/common/interrupt.h"

namespace cellpath::server {

struct ServerLimits {
  /// Largest request message [bytes] (gRPC's max receive size): bigger is RESOURCE_EXHAUSTED.
  int max_message_bytes = 64 << 20;
  /// Most toolpath poses per request.
  std::size_t max_moves = 1'000'000;
  /// Most samples a PlanToolpath may plan: 50,000,000 is 55 hours of motion at 4 ms. The job
  /// holds no sample and no plan, so this bounds the work (with max_request_s), not memory.
  std::size_t max_planned_samples = 50'000'000;
  /// Most samples a ValidateTrajectory may send: they are held (about 300 bytes each).
  std::size_t max_samples = 1'000'000;
  /// Most events listed in a ValidateTrajectory response.
  int max_events = 10'000;
  /// Longest time a request may run [s], whatever its deadline says.
  double max_request_s = 600;
};

/// The call's deadline (capped at max_request_s from now) and its cancellation (client
/// cancel, deadline, server shutdown) as a core::Interrupt.
core::Interrupt MakeInterrupt(grpc::ServerContext* context, const ServerLimits& limits);

}  // namespace cellpath::server
