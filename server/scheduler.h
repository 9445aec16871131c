#pragma once
// Where the server's CPU work runs: a fixed set of worker threads, apart from gRPC's own. A
// call's handler never computes on gRPC's threads and never blocks one: it posts tasks here
// (parse, plan a step, validate a block, load a reply) and returns. Waiting for a slow
// client or for a cell's load holds no worker.
//
// Order: the client addresses with waiting tasks take turns (round robin), so one client
// cannot starve another however many calls it sends; one client's tasks run urgent first
// (short queries), then oldest call first (a batch of plans from one client finishes one
// after the other, instead of all of them at the end).

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <queue>
#include <string>
#include <thread>
#include <vector>

namespace cellpath::server {

class Scheduler {
 public:
  /// Starts `workers` threads (at least 1).
  explicit Scheduler(int workers);
  /// Stop().
  ~Scheduler();
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  /// Runs `task` on a worker, in the order above: `client` is the caller's address, `order`
  /// the call's admission number (smaller: older), `urgent` for tasks that must not wait
  /// behind a client's long jobs. After Stop, tasks are dropped (the call's owner must not
  /// rely on them: the server stops the scheduler only once every call has finished).
  void Post(const std::string& client, std::uint64_t order, bool urgent,
            std::function<void()> task);

  /// Runs no task that has not started, waits for the running ones, joins the workers.
  void Stop();

  /// Tasks waiting for a worker, and tasks running.
  std::size_t waiting() const;
  std::size_t running() const;
  int workers() const { return static_cast<int>(threads_.size()); }

 private:
  struct Task {
    bool urgent;
    std::uint64_t order;
    std::uint64_t sequence;  // FIFO among equals
    std::function<void()> run;
    // std::priority_queue pops the largest: the urgent, then the oldest, first.
    bool operator<(const Task& other) const {
      if (urgent != other.urgent) return !urgent;
      if (order != other.order) return order > other.order;
      return sequence > other.sequence;
    }
  };

  void Work();

  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::map<std::string, std::priority_queue<Task>> queues_;  // by client; guarded by mutex_
  std::deque<std::string> turns_;  // clients with waiting tasks, next first; guarded by mutex_
  std::size_t waiting_ = 0;        // guarded by mutex_
  std::size_t running_ = 0;        // guarded by mutex_
  std::uint64_t sequence_ = 0;     // guarded by mutex_
  bool stopped_ = false;           // guarded by mutex_
  std::vector<std::thread> threads_;
};

}  // namespace cellpath::server
