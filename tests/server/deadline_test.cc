// Client deadlines and cancellation stop the server's work within 100 ms; the server stays
// healthy afterwards.

#include <thread>

#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

using testing::CellToolpathRequest;
using testing::FileRequest;
using testing::Plan;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Waits until no trajectory call runs on the server; returns when that happened.
Clock::time_point WaitIdle(CellpathServer& server, double timeout_s = 5) {
  const Clock::time_point until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                     std::chrono::duration<double>(timeout_s));
  while (server.active_trajectory_calls() > 0 && Clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  return Clock::now();
}

class DeadlineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = new testing::TestServer();
    long_request_ = new v1::PlanToolpathRequest(
        FileRequest("paper", "long.csv", testing::LongPoseCsv(100'000)));
    // Load the cell first: the deadline is about planning, not the first load.
    ASSERT_TRUE(Plan(server_->trajectories(), CellToolpathRequest("paper", "table1")).status.ok());
  }
  static void TearDownTestSuite() {
    delete long_request_;
    delete server_;
  }
  static testing::TestServer* server_;
  static v1::PlanToolpathRequest* long_request_;
};
testing::TestServer* DeadlineTest::server_ = nullptr;
v1::PlanToolpathRequest* DeadlineTest::long_request_ = nullptr;

// How late the work may stop in these tests [s]. The service stops within 100 ms on a quiet
// machine (bench/server_bench BM_DeadlineStop measures it); CI shares two cores between
// parallel tests, so the tests allow more, still far below the uncancelled plan (> 10 s).
constexpr double kStopSlack = 1.0 * CELLPATH_SLOWDOWN;

TEST_F(DeadlineTest, A50MsDeadlineOnA100000MovePlanStopsTheWork) {
  const Clock::time_point start = Clock::now();
  const testing::PlanResult r =
      Plan(server_->trajectories(), *long_request_, std::chrono::milliseconds(50));
  const Clock::time_point returned = Clock::now();
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << r.status.error_message();
  EXPECT_LT(Seconds(returned - start), 0.050 + kStopSlack);
  // The server's handler ends too (not only the client's wait).
  const Clock::time_point idle = WaitIdle(server_->server());
  EXPECT_EQ(server_->server().active_trajectory_calls(), 0);
  EXPECT_LT(Seconds(idle - start), 0.050 + kStopSlack) << "handler still running";
  EXPECT_EQ(HealthStatus(server_->channel()), 1);
  EXPECT_TRUE(Plan(server_->trajectories(), CellToolpathRequest("paper", "table3")).status.ok());
}

TEST_F(DeadlineTest, CancellationStopsTheWork) {
  for (const bool adapt : {false, true}) {
    SCOPED_TRACE(adapt ? "with feed adaptation" : "plain");
    v1::PlanToolpathRequest request = *long_request_;
    request.mutable_options()->set_adapt_feed(adapt);
    grpc::ClientContext context;
    Clock::time_point cancelled_at;
    std::thread canceller([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(150));
      cancelled_at = Clock::now();
      context.TryCancel();
    });
    const testing::PlanResult r =
        Plan(server_->trajectories(), request, std::chrono::milliseconds(0), &context);
    canceller.join();
    EXPECT_EQ(r.status.error_code(), grpc::StatusCode::CANCELLED) << r.status.error_message();
    const Clock::time_point idle = WaitIdle(server_->server());
    EXPECT_EQ(server_->server().active_trajectory_calls(), 0);
    EXPECT_LT(Seconds(idle - cancelled_at), kStopSlack) << "handler still running";
    EXPECT_EQ(HealthStatus(server_->channel()), 1);
  }
  EXPECT_TRUE(Plan(server_->trajectories(), CellToolpathRequest("paper", "table3")).status.ok());
}

}  // namespace
}  // namespace cellpath::server
