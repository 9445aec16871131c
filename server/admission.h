#pragma once
// Which calls the server takes on: each call is admitted before it costs anything but its
// request message, against three budgets: calls in flight (running, queued for a worker,
// streaming to a slow client or waiting for a cell), calls in flight per client address,
// and the memory the calls in flight hold (their requests and what their jobs keep). A call
// beyond a budget is refused at once with RESOURCE_EXHAUSTED, naming the budget, instead of
// queueing without bound; while the server is at a budget, health reports NOT_SERVING.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"

namespace cellpath::server {

struct AdmissionLimits {
  /// Most calls in flight at once (the queue limit: below it no call is refused for load).
  int max_calls = 256;
  /// Most calls in flight from one client address (the peer's IP, without its port).
  int max_calls_per_client = 128;
  /// Most memory the calls in flight may hold [bytes], as Admission::Ticket's estimates.
  std::size_t max_memory_bytes = std::size_t{4} << 30;
};

class Admission {
 public:
  /// `on_saturation(true)` when the server reaches a budget (no new call can be taken),
  /// `(false)` when it is below them again; called outside the lock, in order.
  Admission(const AdmissionLimits& limits, std::function<void(bool)> on_saturation = {});

  /// A call admitted: it holds its place and its memory until the ticket is released or
  /// destroyed.
  class Ticket {
   public:
    Ticket() = default;
    Ticket(Ticket&& other) noexcept { *this = std::move(other); }
    Ticket& operator=(Ticket&& other) noexcept;
    ~Ticket() { Release(); }
    /// The call's admission number: increasing, so a smaller one is an older call.
    std::uint64_t order() const { return order_; }
    const std::string& client() const { return client_; }
    /// Accounts `bytes` more (or fewer, negative) to the call: ResourceExhaustedError when the
    /// memory budget would be exceeded (nothing accounted then).
    absl::Status Grow(std::int64_t bytes);
    void Release();

   private:
    friend class Admission;
    Admission* admission_ = nullptr;
    std::string client_;
    std::uint64_t order_ = 0;
    std::size_t bytes_ = 0;
  };

  /// Admits a call from `client` (an address, as ClientAddress gives it) whose request holds
  /// `bytes`. @returns ResourceExhaustedError naming the budget it would exceed.
  absl::StatusOr<Ticket> Admit(const std::string& client, std::size_t bytes);

  int calls() const;
  std::size_t memory_bytes() const;
  bool saturated() const;
  const AdmissionLimits& limits() const { return limits_; }

 private:
  void Release(Ticket* ticket);
  absl::Status Grow(Ticket* ticket, std::int64_t bytes);
  // Whether a budget is reached; the caller holds mutex_.
  bool SaturatedLocked() const;
  // Reports a change of saturation after a change made under the lock.
  void Notify(bool was, bool now);

  const AdmissionLimits limits_;
  std::function<void(bool)> on_saturation_;
  mutable std::mutex mutex_;
  std::mutex notify_mutex_;  // orders the notifications
  int calls_ = 0;
  std::size_t bytes_ = 0;
  std::uint64_t next_order_ = 1;
  std::map<std::string, int> per_client_;
};

/// The client's address of a gRPC peer string without its port: "ipv4:127.0.0.1:5555" →
/// "ipv4:127.0.0.1", "ipv6:[::1]:5555" → "ipv6:[::1]", anything else as it is.
std::string ClientAddress(const std::string& peer);

}  // namespace cellpath::server
