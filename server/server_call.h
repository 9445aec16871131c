#pragma once
// What every call of cellpathd shares: the server's parts it uses (CallEnv) and a base class
// (ServerCall) for the reactors of gRPC's callback API, one per RPC kind. A call is admitted
// first (Admission), then runs its work as tasks on the server's Scheduler and never blocks a
// gRPC thread; it is kept alive by references (each posted task, each wait for a cell, the
// monitor's watch, gRPC until OnDone) and deleted by the last one. Its work sees one
// core::Interrupt: the client's deadline, the client's cancellation, the monitor's verdicts
// (the server's time limit, a stall; each the status the call ends with) and the server's
// stop.

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "core/common/interrupt.h"
#include "core/scene/mesh_sandbox.h"
#include "server/admission.h"
#include "server/auth.h"
#include "server/cell_cache.h"
#include "server/limits.h"
#include "server/request_log.h"
#include "server/scheduler.h"

namespace cellpath::server {

class CallMonitor;

/// The parts of the server a call uses; they outlive every call.
struct CallEnv {
  CellCache* cells = nullptr;
  /// The tokens calls must bring (null: none).
  const Authenticator* authenticator = nullptr;
  Scheduler* scheduler = nullptr;
  /// Where a request's mesh waits for its sandboxed parse (mesh_sandbox).
  Scheduler* parsers = nullptr;
  const core::MeshSandbox* mesh_sandbox = nullptr;
  Admission* admission = nullptr;
  CallMonitor* monitor = nullptr;
  ServerLimits limits;
  /// Set when the server stops for good (SIGTERM's grace is over): every call's work stops.
  std::atomic<bool> stopping{false};
  /// Calls in flight (admitted, not yet done), for tests and logs.
  std::atomic<int> calls{0};
};

class ServerCall {
 public:
  using Clock = core::Interrupt::Clock;

  ServerCall(CallEnv* env, grpc::CallbackServerContext* context, const char* method);
  virtual ~ServerCall();
  ServerCall(const ServerCall&) = delete;
  ServerCall& operator=(const ServerCall&) = delete;

  void Ref() { refs_.fetch_add(1, std::memory_order_relaxed); }
  void Unref() {
    if (refs_.fetch_sub(1, std::memory_order_acq_rel) == 1) delete this;
  }

  /// Marks the call cancelled: its work's next interrupt check fires. A non-OK `reason` (the
  /// first one is kept) is the status the call finishes with; without one, CancelStatus
  /// tells the deadline from a cancellation. Thread-safe.
  void Cancel(const absl::Status& reason = absl::OkStatus());
  bool cancelled() const { return cancelled_.load(std::memory_order_relaxed); }

  /// Called by the monitor every ~100 ms while the call is watched: stops a call past the
  /// server's time limit, and lets the call look for a stall (Stalled).
  void Monitor(Clock::time_point now);

 protected:
  /// Authorizes the call (its bearer token, server/auth.h), then admits it from its peer
  /// with `bytes` of request. @returns UnauthenticatedError, or ResourceExhaustedError
  /// naming the budget that is full.
  absl::Status Admit(std::size_t bytes);
  /// Posts `task` on the scheduler under this call's client and admission order, holding a
  /// reference until it has run.
  void Post(bool urgent, std::function<void()> task);
  /// Posts `task` (which parses a request's mesh) on the parsers, holding a reference.
  void PostParse(std::function<void()> task);
  /// What OnDone does: stops the watch, releases the admission ticket, counts the call done
  /// and drops gRPC's reference. A cancelled call's last reference (its wait for a loading
  /// cell) may keep the object a while; it holds no budget then.
  void Done();
  /// Waits for the cell `cell_id` (CellCache::Acquire), `done` called with it; a call that
  /// is cancelled meanwhile stops waiting (StopWaitingForCell), so it holds nothing while
  /// the load lasts.
  void WaitForCell(const std::string& cell_id, CellCache::Callback done);
  /// Ends the wait of WaitForCell, if any, its callback called now with CancelledError.
  void StopWaitingForCell();
  /// Watches the call (monitor) until Unwatch (Done).
  void Watch();
  void Unwatch();
  /// The status to finish with once the work stopped for a cancellation: the reason given
  /// to Cancel, DEADLINE_EXCEEDED when the deadline passed, else CANCELLED.
  absl::Status CancelStatus() const;
  /// Whether the call waits on its client with no progress since `since` for longer than
  /// the stall limit; the derived class answers under its own lock.
  virtual bool Stalled(Clock::time_point now) = 0;
  /// Called once the server's time limit cancelled the call: finishes it with that reason
  /// as soon as its work has stopped (the call's OnCancel path). gRPC is not asked to cancel
  /// (its CANCELLED would replace the reason) unless the call is still open a second later.
  virtual void OnLimit() = 0;

  CallEnv* const env_;
  grpc::CallbackServerContext* const context_;
  const std::string client_;
  RequestLog log_;
  Admission::Ticket ticket_;
  const core::Interrupt interrupt_;

 private:
  std::atomic<int> refs_{1};  // gRPC's, released in OnDone
  std::atomic<bool> cancelled_{false};
  mutable std::mutex reason_mutex_;
  absl::Status reason_;            // guarded by reason_mutex_
  const Clock::time_point limit_;  // the server's time limit for this call
  bool watched_ = false;
  std::atomic<std::uint64_t> cell_wait_{0};  // CellCache::Acquire's id, 0 for none
  bool stall_cancelled_ = false;             // the monitor's thread only
  bool limit_forced_ = false;                // the monitor's thread only
};

/// Calls Monitor on every watched call about every 100 ms, on a thread of its own.
class CallMonitor {
 public:
  CallMonitor();
  ~CallMonitor();
  void Add(ServerCall* call);     // takes a reference
  void Remove(ServerCall* call);  // drops it
 private:
  void Loop();
  std::mutex mutex_;
  std::condition_variable wake_;
  std::set<ServerCall*> calls_;
  bool stopped_ = false;
  std::thread thread_;
};

/// The interrupt of a call's work: `deadline`, or once `cancelled` or `stopping` is set.
core::Interrupt CallInterrupt(core::Interrupt::Clock::time_point deadline,
                              const std::atomic<bool>* cancelled,
                              const std::atomic<bool>* stopping);

}  // namespace cellpath::server
