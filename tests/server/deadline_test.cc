// Client deadlines and cancellation stop the server's work within 100 ms; the server stays
// healthy afterwards. The server's own time limit (--max-request-s) ends a call of each kind
// with DEADLINE_EXCEEDED naming the flag.

#include <thread>

#include "proto/joint_sample_chunks.h"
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

// --max-request-s of 0.5 s: a long plan, a ValidateTrajectory whose client keeps sending a
// sample every 100 ms (slow, never stalled), and a GetCell waiting for a slow load each end
// at the limit with its reason, not a bare CANCELLED.
TEST(RequestLimitTest, TheServersTimeLimitEndsEachKindOfCallNamingTheFlag) {
  testing::TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  ServerLimits limits;
  limits.max_request_s = 0.5;
  testing::TestServer server(root, limits);
  ASSERT_TRUE(server.server().cells().Get("paper").ok());  // the load is not a call's
  const testing::PlanResult table1 =
      Plan(server.trajectories(), CellToolpathRequest("paper", "table1"));
  ASSERT_TRUE(table1.status.ok()) << table1.status.error_message();
  const auto expect_limit = [&](const grpc::Status& status, Clock::time_point start) {
    EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
    EXPECT_NE(status.error_message().find("--max-request-s"), std::string::npos)
        << status.error_message();
    EXPECT_LT(Seconds(Clock::now() - start), 0.5 + kStopSlack);
  };
  {
    SCOPED_TRACE("PlanToolpath");
    const Clock::time_point start = Clock::now();
    expect_limit(
        Plan(server.trajectories(), FileRequest("paper", "long.csv", testing::LongPoseCsv(100'000)))
            .status,
        start);
  }
  {
    SCOPED_TRACE("ValidateTrajectory");
    v1::JointSampleChunk all;
    all.set_sample_count(table1.samples.sample_count());
    *all.mutable_times_s() = table1.samples.times_s();
    *all.mutable_joint_positions_deg() = table1.samples.joint_positions_deg();
    grpc::ClientContext context;
    v1::ValidateTrajectoryResponse response;
    const Clock::time_point start = Clock::now();
    std::unique_ptr<grpc::ClientWriter<v1::ValidateTrajectoryRequest>> writer =
        server.trajectories().ValidateTrajectory(&context, &response);
    v1::ValidateTrajectoryRequest message;
    message.mutable_settings()->set_cell_id("paper");
    writer->Write(message);
    for (int i = 0; i < all.sample_count(); ++i) {
      message.Clear();
      *message.mutable_sample_chunk() = api::SliceJointSamples(all, i, 1);
      if (!writer->Write(message)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    writer->WritesDone();
    expect_limit(writer->Finish(), start);
  }
  {
    SCOPED_TRACE("GetCell");
    // A cell whose load outlasts the limit: 2 M triangles of workpiece.
    testing::AddSheetCell(root, "big", 1000);
    grpc::ClientContext context;
    v1::GetCellRequest request;
    request.set_cell_id("big");
    v1::GetCellResponse response;
    const Clock::time_point start = Clock::now();
    expect_limit(server.cells().GetCell(&context, request, &response), start);
  }
  EXPECT_EQ(HealthStatus(server.channel()), 1);
}

}  // namespace
}  // namespace cellpath::server
