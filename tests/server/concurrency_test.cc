// Concurrent clients on one cached cell get the results of a serial run.

#include <thread>

#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

using testing::CellToolpathRequest;
using testing::Plan;
using testing::PlanResult;

TEST(ConcurrencyTest, SixteenClientsPlanningOnOneCellMatchASerialRun) {
  testing::TestServer server;
  const v1::PlanToolpathRequest request = CellToolpathRequest("paper", "table3");
  const PlanResult serial = Plan(server.trajectories(), request);
  ASSERT_TRUE(serial.status.ok()) << serial.status.error_message();
  const int loads = server.server().cells().load_count();

  constexpr int kClients = 16;
  std::vector<PlanResult> results(kClients);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      // Each client on its own channel (its own connection).
      std::unique_ptr<v1::TrajectoryService::Stub> stub =
          v1::TrajectoryService::NewStub(server.NewChannel());
      results[static_cast<size_t>(i)] = Plan(*stub, request);
    });
  }
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(server.server().cells().load_count(), loads);  // one cached cell, no reload
  for (const PlanResult& r : results) {
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    ASSERT_EQ(r.samples.sample_count(), serial.samples.sample_count());
    // Bit-identical: the same cell, the same code, no shared scratch.
    ASSERT_EQ(r.samples.SerializeAsString(), serial.samples.SerializeAsString());
    ASSERT_EQ(r.events.size(), serial.events.size());
    EXPECT_EQ(r.summary.SerializeAsString(), serial.summary.SerializeAsString());
  }
}

}  // namespace
}  // namespace cellpath::server
