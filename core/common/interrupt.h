#pragma once
/// A request's deadline and cancel flag as plain values, checked by core's long-running
/// stages (planning, sampling, validation, collision sweeps) between units of work, so that
/// a client's deadline or cancellation stops a large job within milliseconds. core knows
/// nothing of gRPC: the server turns its call's deadline and cancellation into this.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>

#include "absl/status/status.h"

namespace cellpath::core {

class Interrupt {
 public:
  using Clock = std::chrono::steady_clock;

  /// Never fires.
  Interrupt() = default;
  /// Fires once `deadline` has passed.
  explicit Interrupt(Clock::time_point deadline) : deadline_(deadline) {}
  /// Fires once `deadline` has passed or `cancelled` returns true. `cancelled` may be empty;
  /// it is called from the thread doing the work and must be cheap and thread-safe.
  Interrupt(Clock::time_point deadline, std::function<bool()> cancelled)
      : deadline_(deadline), cancelled_(std::move(cancelled)) {}
  /// Fires once the flag is set (or the deadline has passed). The flag must outlive this.
  Interrupt(Clock::time_point deadline, const std::atomic<bool>* flag)
      : deadline_(deadline), cancelled_(flag == nullptr ? std::function<bool()>() : [flag] {
          return flag->load(std::memory_order_relaxed);
        }) {}

  Clock::time_point deadline() const { return deadline_; }

  /// True once the deadline has passed or the work was cancelled. Reads the clock: call it
  /// between units of work of a few microseconds or more, not in innermost loops.
  bool Fired() const { return !Check().ok(); }

  /// OkStatus, DeadlineExceededError ("the deadline passed before the <what> finished") or
  /// CancelledError ("the request was cancelled during the <what>").
  /// The deadline is checked first: a transport that also marks a call cancelled at its
  /// deadline (gRPC does) still reports DEADLINE_EXCEEDED.
  absl::Status Check(const char* what = "request") const {
    const Clock::time_point now = Clock::now();
    if (deadline_ != Clock::time_point::max() && now >= deadline_) {
      return absl::DeadlineExceededError(std::string("the deadline passed before the ") + what +
                                         " finished");
    }
    // The cancel callback may take a lock in the transport (gRPC's IsCancelled does): ask it
    // at most once per kCancelPollInterval of work, which keeps a stop within ~1 ms of the
    // cancellation while a planner checking per corner does not pay for it per corner.
    // Between polls an OK answer stands; a cancellation is asked again on every check (the
    // work stops then anyway), so Fired() and a Check() right after it agree.
    const int64_t ticks = now.time_since_epoch().count();
    if (cancelled_ && (seen_cancelled_.load(std::memory_order_relaxed) ||
                       ticks >= next_cancel_poll_.load(std::memory_order_relaxed))) {
      next_cancel_poll_.store(
          ticks + std::chrono::duration_cast<Clock::duration>(kCancelPollInterval).count(),
          std::memory_order_relaxed);
      seen_cancelled_.store(cancelled_(), std::memory_order_relaxed);
    }
    if (seen_cancelled_.load(std::memory_order_relaxed)) {
      return absl::CancelledError(std::string("the request was cancelled during the ") + what);
    }
    return absl::OkStatus();
  }

  Interrupt(const Interrupt& other)
      : deadline_(other.deadline_),
        cancelled_(other.cancelled_),
        next_cancel_poll_(0),
        seen_cancelled_(other.seen_cancelled_.load(std::memory_order_relaxed)) {}
  Interrupt& operator=(const Interrupt& other) {
    deadline_ = other.deadline_;
    cancelled_ = other.cancelled_;
    next_cancel_poll_.store(0, std::memory_order_relaxed);
    seen_cancelled_.store(other.seen_cancelled_.load(std::memory_order_relaxed),
                          std::memory_order_relaxed);
    return *this;
  }

 private:
  Clock::time_point deadline_ = Clock::time_point::max();
  std::function<bool()> cancelled_;
  static constexpr std::chrono::milliseconds kCancelPollInterval{1};
  // Clock ticks from which the cancel callback is asked again (relaxed: a hint shared by the
  // threads that may check one interrupt).
  mutable std::atomic<int64_t> next_cancel_poll_{0};
  mutable std::atomic<bool> seen_cancelled_{false};
};

/// Checks `interrupt` (may be null: never fires) every `period` calls of Poll(), so a loop
/// over cheap steps pays for the clock only now and then.
class InterruptPoller {
 public:
  InterruptPoller(const Interrupt* interrupt, int period)
      : interrupt_(interrupt), period_(period) {}

  /// OkStatus, or the interrupt's status when it has fired (checked every period-th call).
  absl::Status Poll(const char* what) {
    if (interrupt_ == nullptr || ++count_ < period_) return absl::OkStatus();
    count_ = 0;
    return interrupt_->Check(what);
  }

 private:
  const Interrupt* interrupt_;
  int period_;
  int count_ = 0;
};

}  // namespace cellpath::core
