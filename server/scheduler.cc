#include "server/scheduler.h"

#include <algorithm>
#include <utility>

namespace cellpath::server {

Scheduler::Scheduler(int workers) {
  const int n = std::max(1, workers);
  threads_.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) threads_.emplace_back([this] { Work(); });
}

Scheduler::~Scheduler() { Stop(); }

void Scheduler::Post(const std::string& client, std::uint64_t order, bool urgent,
                     std::function<void()> task) {
  {
    const std::lock_guard lock(mutex_);
    if (stopped_) return;
    std::priority_queue<Task>& queue = queues_[client];
    if (queue.empty()) turns_.push_back(client);
    queue.push(Task{urgent, order, sequence_++, std::move(task)});
    ++waiting_;
  }
  ready_.notify_one();
}

void Scheduler::Stop() {
  {
    const std::lock_guard lock(mutex_);
    if (stopped_ && threads_.empty()) return;
    stopped_ = true;
    queues_.clear();
    turns_.clear();
    waiting_ = 0;
  }
  ready_.notify_all();
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
}

std::size_t Scheduler::waiting() const {
  const std::lock_guard lock(mutex_);
  return waiting_;
}

std::size_t Scheduler::running() const {
  const std::lock_guard lock(mutex_);
  return running_;
}

void Scheduler::Work() {
  bool ran = false;
  for (;;) {
    std::function<void()> run;
    {
      std::unique_lock lock(mutex_);
      if (ran) --running_;
      ready_.wait(lock, [&] { return stopped_ || !turns_.empty(); });
      if (stopped_) return;
      const std::string client = std::move(turns_.front());
      turns_.pop_front();
      auto it = queues_.find(client);
      // top() is const: the task's function is moved out before pop() drops it.
      run = std::move(const_cast<Task&>(it->second.top()).run);
      it->second.pop();
      --waiting_;
      ++running_;
      if (it->second.empty()) {
        queues_.erase(it);
      } else {
        turns_.push_back(client);  // its next task waits for the other clients' turns
      }
    }
    run();
    run = nullptr;  // what the task holds goes before the worker counts as free
    ran = true;
  }
}

}  // namespace cellpath::server
