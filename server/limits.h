#pragma once
// What one request may ask of the server.

#include <cstddef>

namespace cellpath::server {

struct ServerLimits {
  /// Largest request message [bytes] (gRPC's max receive size): bigger is RESOURCE_EXHAUSTED.
  int max_message_bytes = 64 << 20;
  /// Most toolpath poses per request.
  std::size_t max_moves = 1'000'000;
  /// Most samples a PlanToolpath may plan: 50,000,000 is 55 hours of motion at 4 ms. The job
  /// holds no sample and no plan, so this bounds the work (with max_request_s), not memory.
  std::size_t max_planned_samples = 50'000'000;
  /// Most samples a ValidateTrajectory may send. They are validated as they arrive and not
  /// held, so this too bounds the work, not memory.
  std::size_t max_samples = 10'000'000;
  /// Most events listed in a ValidateTrajectory response.
  int max_events = 10'000;
  /// Longest time a request may run [s], whatever its deadline says.
  double max_request_s = 600;
  /// A stream that makes no progress for this long [s] is cancelled: a PlanToolpath whose
  /// client reads nothing (a write outstanding), a ValidateTrajectory whose client sends
  /// nothing (a read outstanding).
  double stall_s = 30;
};

}  // namespace cellpath::server
