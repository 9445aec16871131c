// The real cellpathd binary: SIGTERM during a request drains it and exits 0.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <thread>

#include "tests/common/cellpathd_process.h"
#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

using Clock = std::chrono::steady_clock;

// cellpathd as a child process on the source cells, its port read from the line it prints.
class Daemon : public cellpath::testing::CellpathdProcess {
 public:
  explicit Daemon(const std::vector<std::string>& extra)
      : CellpathdProcess(CELLPATHD, testing::kSourceCells, extra) {}
};

// Plans `request` on a fresh channel to `address` in a thread; the result when joined.
struct Request {
  testing::PlanResult result;
  std::thread thread;
  Request(const std::string& address, const v1::PlanToolpathRequest& request) {
    thread = std::thread([this, address, request] {
      grpc::ChannelArguments arguments;
      arguments.SetMaxReceiveMessageSize(-1);
      auto stub = v1::TrajectoryService::NewStub(
          grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), arguments));
      result = testing::Plan(*stub, request);
    });
  }
};

// Waits until the daemon answers health checks.
bool Healthy(const std::string& address) {
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  for (int i = 0; i < 200; ++i) {
    if (HealthStatus(channel) == 1) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

TEST(SigtermTest, DrainsAnInFlightRequestAndExitsZero) {
  Daemon daemon({"--drain-s", "30"});
  ASSERT_TRUE(Healthy(daemon.address()));
  Request request(daemon.address(),
                  testing::FileRequest("paper", "long.csv", testing::LongPoseCsv(3000)));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  daemon.Signal(SIGTERM);
  request.thread.join();
  EXPECT_EQ(daemon.Wait(std::chrono::seconds(30)), 0);
  // Drained: the request finished (or, had it not started yet, was refused cleanly).
  const grpc::StatusCode code = request.result.status.error_code();
  EXPECT_TRUE(code == grpc::StatusCode::OK || code == grpc::StatusCode::UNAVAILABLE)
      << request.result.status.error_message();
  if (code == grpc::StatusCode::OK) {
    EXPECT_EQ(request.result.summaries, 1);
  }
}

TEST(SigtermTest, CancelsWhatOutlastsTheDrainAndExitsZero) {
  Daemon daemon({"--drain-s", "0.2"});
  ASSERT_TRUE(Healthy(daemon.address()));
  Request request(daemon.address(),
                  testing::FileRequest("paper", "long.csv", testing::LongPoseCsv(100'000)));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const Clock::time_point signalled = Clock::now();
  daemon.Signal(SIGTERM);
  EXPECT_EQ(daemon.Wait(std::chrono::seconds(10)), 0);
  // The drain (0.2 s), then the cancelled work stops (within 100 ms on a quiet machine; CI
  // shares two cores between parallel tests, hence the slack).
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - signalled).count(),
            0.2 + 1.5 * CELLPATH_SLOWDOWN);
  request.thread.join();
  const grpc::StatusCode code = request.result.status.error_code();
  EXPECT_TRUE(code == grpc::StatusCode::CANCELLED || code == grpc::StatusCode::UNAVAILABLE)
      << static_cast<int>(code) << " " << request.result.status.error_message();
}

TEST(SigtermTest, SigintStopsAnIdleServer) {
  Daemon daemon({});
  ASSERT_TRUE(Healthy(daemon.address()));
  daemon.Signal(SIGINT);
  EXPECT_EQ(daemon.Wait(std::chrono::seconds(10)), 0);
}

}  // namespace
}  // namespace cellpath::server
