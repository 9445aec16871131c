// The server's Scheduler (client addresses in turn; urgent, then oldest call first) and its
// Admission (budgets, saturation), on their own.

#include "server/scheduler.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "server/admission.h"

namespace cellpath::server {
namespace {

// Holds the scheduler's only worker until Release, so that tasks queue up behind it.
class Gate {
 public:
  void Wait() {
    std::unique_lock lock(mutex_);
    open_.wait(lock, [&] { return released_; });
  }
  void Release() {
    {
      const std::lock_guard lock(mutex_);
      released_ = true;
    }
    open_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable open_;
  bool released_ = false;
};

TEST(SchedulerTest, ClientsTakeTurnsAndOneClientsUrgentThenOldestTasksGoFirst) {
  Scheduler scheduler(1);
  Gate gate;
  std::atomic<bool> started{false};
  scheduler.Post("gate", 0, false, [&] {
    started = true;
    gate.Wait();
  });
  while (!started) std::this_thread::yield();
  std::mutex mutex;
  std::vector<std::string> ran;
  const auto task = [&](std::string name) {
    return [&, name] {
      const std::lock_guard lock(mutex);
      ran.push_back(name);
    };
  };
  // Client a: five tasks of calls 5, 3, 4 (two), and an urgent one of call 9.
  scheduler.Post("a", 5, false, task("a5"));
  scheduler.Post("a", 3, false, task("a3"));
  scheduler.Post("a", 4, false, task("a4"));
  scheduler.Post("a", 4, false, task("a4'"));
  scheduler.Post("a", 9, true, task("a9!"));
  // Client b comes later with two, client c with one.
  scheduler.Post("b", 7, false, task("b7"));
  scheduler.Post("b", 6, false, task("b6"));
  scheduler.Post("c", 8, false, task("c8"));
  EXPECT_EQ(scheduler.waiting(), 8u);
  gate.Release();
  const auto count = [&] {
    const std::lock_guard lock(mutex);
    return ran.size();
  };
  while (count() < 8) std::this_thread::yield();
  scheduler.Stop();
  const std::vector<std::string> expected = {"a9!", "b6", "c8", "a3", "b7", "a4", "a4'", "a5"};
  EXPECT_EQ(ran, expected);
}

TEST(SchedulerTest, StopDropsWhatHasNotStartedAndWaitsForWhatRuns) {
  Scheduler scheduler(2);
  Gate gate;
  std::atomic<int> running{0}, finished{0}, dropped_ran{0};
  for (int i = 0; i < 2; ++i) {
    scheduler.Post("x", static_cast<std::uint64_t>(i), false, [&] {
      ++running;
      gate.Wait();
      ++finished;
    });
  }
  while (running < 2) std::this_thread::yield();
  for (int i = 0; i < 10; ++i) scheduler.Post("y", 9, false, [&] { ++dropped_ran; });
  std::thread stopper([&] { scheduler.Stop(); });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  gate.Release();
  stopper.join();
  EXPECT_EQ(finished, 2);
  EXPECT_EQ(dropped_ran, 0);
  scheduler.Post("z", 0, false, [&] { ++dropped_ran; });  // after Stop: dropped
  EXPECT_EQ(dropped_ran, 0);
}

TEST(AdmissionTest, BudgetsRefuseNamingTheirFlagAndSaturationIsReportedBothWays) {
  AdmissionLimits limits;
  limits.max_calls = 3;
  limits.max_calls_per_client = 2;
  limits.max_memory_bytes = 1000;
  std::vector<bool> reports;
  Admission admission(limits, [&](bool saturated) { reports.push_back(saturated); });
  absl::StatusOr<Admission::Ticket> a1 = admission.Admit("a", 100);
  absl::StatusOr<Admission::Ticket> a2 = admission.Admit("a", 100);
  ASSERT_TRUE(a1.ok() && a2.ok());
  EXPECT_LT(a1->order(), a2->order());
  absl::StatusOr<Admission::Ticket> a3 = admission.Admit("a", 100);
  EXPECT_EQ(a3.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(a3.status().message().find("--max-calls-per-client"), std::string::npos);
  absl::StatusOr<Admission::Ticket> big = admission.Admit("b", 900);
  EXPECT_EQ(big.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(big.status().message().find("--max-call-memory-mb"), std::string::npos);
  EXPECT_NE(big.status().message().find("retry later"), std::string::npos);  // busy now
  // A request bigger than the whole budget never fits: no "retry later".
  absl::StatusOr<Admission::Ticket> never = admission.Admit("b", 1001);
  EXPECT_EQ(never.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(never.status().message().find("whole memory budget"), std::string::npos);
  EXPECT_EQ(never.status().message().find("retry later"), std::string::npos);
  EXPECT_TRUE(reports.empty());
  absl::StatusOr<Admission::Ticket> b1 = admission.Admit("b", 100);
  ASSERT_TRUE(b1.ok());
  EXPECT_TRUE(admission.saturated());
  EXPECT_EQ(reports, std::vector<bool>{true});
  absl::StatusOr<Admission::Ticket> c1 = admission.Admit("c", 1);
  EXPECT_EQ(c1.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(c1.status().message().find("--max-calls)"), std::string::npos) << c1.status();
  // A ticket grows within the budget only.
  EXPECT_EQ(b1->Grow(800).code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(b1->Grow(600).ok());
  EXPECT_EQ(admission.memory_bytes(), 900u);
  a2->Release();
  EXPECT_FALSE(admission.saturated());
  EXPECT_EQ(reports, (std::vector<bool>{true, false}));
  EXPECT_EQ(admission.calls(), 2);
  { Admission::Ticket moved = std::move(*b1); }  // released with its memory
  EXPECT_EQ(admission.calls(), 1);
  EXPECT_EQ(admission.memory_bytes(), 100u);
}

TEST(AdmissionTest, ClientAddressDropsThePort) {
  EXPECT_EQ(ClientAddress("ipv4:127.0.0.1:5555"), "ipv4:127.0.0.1");
  EXPECT_EQ(ClientAddress("ipv6:[::1]:5555"), "ipv6:[::1]");
  EXPECT_EQ(ClientAddress("unix:/tmp/socket"), "unix:/tmp/socket");
}

}  // namespace
}  // namespace cellpath::server
