// Clients that hold calls open without progress, and more calls than the server takes: none
// of them holds a worker thread, a good request is served meanwhile, a stalled stream is
// cancelled after the stall limit, and a busy server refuses at once, naming the budget, and
// says so through health checking.

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

using Clock = std::chrono::steady_clock;
using testing::TestServer;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Waits until `done` holds or `timeout_s` passed; whether it held.
template <typename Condition>
bool WaitFor(Condition done, double timeout_s) {
  const Clock::time_point until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                     std::chrono::duration<double>(timeout_s));
  while (!done()) {
    if (Clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// A channel whose client buffers little of what it does not read: a 64 KiB stream window
// that does not grow (gRPC's bandwidth probe would widen it to megabytes).
std::shared_ptr<grpc::Channel> NarrowChannel(const TestServer& server) {
  grpc::ChannelArguments arguments;
  arguments.SetMaxReceiveMessageSize(-1);
  arguments.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  arguments.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 64 << 10);
  return grpc::CreateCustomChannel(server.address(), grpc::InsecureChannelCredentials(), arguments);
}

// A PlanToolpath stream whose client never reads, on a channel of its own.
struct StalledReader {
  StalledReader(const TestServer& server, const v1::PlanToolpathRequest& request)
      : channel(NarrowChannel(server)), stub(v1::TrajectoryService::NewStub(channel)) {
    reader = stub->PlanToolpath(&context, request);
  }
  grpc::Status Finish() {
    context.TryCancel();
    v1::PlanToolpathResponse message;
    while (reader->Read(&message)) {
    }
    return reader->Finish();
  }
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::TrajectoryService::Stub> stub;
  grpc::ClientContext context;
  std::unique_ptr<grpc::ClientReader<v1::PlanToolpathResponse>> reader;
};

// A ValidateTrajectory stream whose client sends its settings and then nothing.
struct StalledUploader {
  StalledUploader(const TestServer& server, const std::string& cell)
      : channel(server.NewChannel()), stub(v1::TrajectoryService::NewStub(channel)) {
    writer = stub->ValidateTrajectory(&context, &response);
    v1::ValidateTrajectoryRequest settings;
    settings.mutable_settings()->set_cell_id(cell);
    writer->Write(settings);
  }
  grpc::Status Finish() {
    context.TryCancel();
    return writer->Finish();
  }
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::TrajectoryService::Stub> stub;
  grpc::ClientContext context;
  v1::ValidateTrajectoryResponse response;
  std::unique_ptr<grpc::ClientWriter<v1::ValidateTrajectoryRequest>> writer;
};

// Table 3 end to end: OK, every sample delivered.
void ExpectGoodRequestServed(TestServer& server, double within_s) {
  auto channel = server.NewChannel();
  auto stub = v1::TrajectoryService::NewStub(channel);
  const Clock::time_point start = Clock::now();
  const testing::PlanResult result =
      testing::Plan(*stub, testing::CellToolpathRequest("paper", "table3"));
  EXPECT_TRUE(result.status.ok()) << result.status.error_message();
  EXPECT_EQ(result.summaries, 1);
  // The header's count is a lower bound (the feed schedule); the summary has the final one.
  EXPECT_GE(static_cast<size_t>(result.samples.sample_count()), result.header.sample_count());
  EXPECT_EQ(result.samples.sample_count(), result.summary.trajectory().sample_count());
  EXPECT_LT(SecondsSince(start), within_s);
}

ServerOptions Options(double stall_s) {
  ServerOptions options = TestServer::Options(testing::kSourceCells);
  options.workers = 2;
  options.limits.stall_s = stall_s;
  return options;
}

// The server's work is done: no task waits or runs.
bool Idle(TestServer& server) {
  return server.server().scheduler().waiting() == 0 && server.server().scheduler().running() == 0;
}

TEST(SlowClientTest, AHundredReadersThatNeverReadHoldNoWorkerAndAreCancelledAfterTheStallLimit) {
  const double stall_s = 20.0 * CELLPATH_SLOWDOWN;
  TestServer server(Options(stall_s));
  ExpectGoodRequestServed(server, 30);  // loads the cell
  // 5,000 moves: 80 s of motion, far more samples than the client's receive window holds.
  v1::PlanToolpathRequest long_plan =
      testing::FileRequest("paper", "long.csv", testing::LongPoseCsv(5'000));
  long_plan.mutable_options()->set_validate(false);
  std::vector<std::unique_ptr<StalledReader>> readers;
  const Clock::time_point start = Clock::now();
  for (int i = 0; i < 100; ++i)
    readers.push_back(std::make_unique<StalledReader>(server, long_plan));
  ASSERT_TRUE(WaitFor([&] { return server.server().admission().calls() >= 100; }, 30));
  // Each job runs until its chunks fill the client's window and its own queue, then waits
  // for the client: the workers go idle with a hundred calls in flight.
  ASSERT_TRUE(WaitFor([&] { return Idle(server); }, stall_s / 2));
  EXPECT_EQ(server.server().admission().calls(), 100);
  EXPECT_EQ(HealthStatus(server.channel()), 1);
  ExpectGoodRequestServed(server, 1.0 * CELLPATH_SLOWDOWN);
  ExpectGoodRequestServed(server, 1.0 * CELLPATH_SLOWDOWN);
  ASSERT_LT(SecondsSince(start), stall_s);
  // The good calls leave (their OnDone may trail their status), the stalled ones stay.
  EXPECT_TRUE(WaitFor([&] { return server.server().admission().calls() == 100; }, 2));
  // The stall limit ends them; the server holds nothing of them afterwards.
  EXPECT_TRUE(WaitFor([&] { return server.server().admission().calls() == 0; }, stall_s + 10));
  EXPECT_TRUE(WaitFor([&] { return server.server().active_calls() == 0; }, 5));
  for (auto& reader : readers) {
    const grpc::Status status = reader->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  }
  ExpectGoodRequestServed(server, 1.0 * CELLPATH_SLOWDOWN);
}

TEST(SlowClientTest, AHundredUploadsThatStopSendingHoldNoWorkerAndAreCancelled) {
  const double stall_s = 10.0 * CELLPATH_SLOWDOWN;
  TestServer server(Options(stall_s));
  ExpectGoodRequestServed(server, 30);
  std::vector<std::unique_ptr<StalledUploader>> uploads;
  const Clock::time_point start = Clock::now();
  for (int i = 0; i < 100; ++i)
    uploads.push_back(std::make_unique<StalledUploader>(server, "paper"));
  ASSERT_TRUE(WaitFor([&] { return server.server().admission().calls() >= 100; }, 30));
  ASSERT_TRUE(WaitFor([&] { return Idle(server); }, stall_s / 2));
  ExpectGoodRequestServed(server, 1.0 * CELLPATH_SLOWDOWN);
  ASSERT_LT(SecondsSince(start), stall_s);
  EXPECT_TRUE(WaitFor([&] { return server.server().admission().calls() == 0; }, stall_s + 10));
  for (auto& upload : uploads) {
    const grpc::Status status = upload->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  }
}

TEST(SlowClientTest, ABusyServerRefusesAtOnceNamingTheLimitAndReportsNotServing) {
  ServerOptions options = Options(60);
  options.admission.max_calls = 4;
  TestServer server(options);
  ExpectGoodRequestServed(server, 30);
  const v1::PlanToolpathRequest long_plan =
      testing::FileRequest("paper", "long.csv", testing::LongPoseCsv(20'000));
  std::vector<std::unique_ptr<StalledReader>> readers;
  for (int i = 0; i < 4; ++i) readers.push_back(std::make_unique<StalledReader>(server, long_plan));
  ASSERT_TRUE(WaitFor([&] { return server.server().admission().calls() == 4; }, 10));
  EXPECT_EQ(HealthStatus(server.channel()), 2);  // NOT_SERVING while full
  {
    auto stub = v1::TrajectoryService::NewStub(server.NewChannel());
    const Clock::time_point start = Clock::now();
    const testing::PlanResult refused =
        testing::Plan(*stub, testing::CellToolpathRequest("paper", "table3"));
    EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(refused.status.error_message().find("--max-calls"), std::string::npos)
        << refused.status.error_message();
    EXPECT_LT(SecondsSince(start), 1.0 * CELLPATH_SLOWDOWN);
    grpc::ClientContext context;
    v1::GetCellRequest request;
    request.set_cell_id("paper");
    v1::GetCellResponse response;
    EXPECT_EQ(server.cells().GetCell(&context, request, &response).error_code(),
              grpc::StatusCode::RESOURCE_EXHAUSTED);
  }
  for (auto& reader : readers) reader->Finish();
  ASSERT_TRUE(WaitFor([&] { return server.server().admission().calls() == 0; }, 10));
  EXPECT_EQ(HealthStatus(server.channel()), 1);
  ExpectGoodRequestServed(server, 1.0 * CELLPATH_SLOWDOWN);
}

TEST(SlowClientTest, OneClientAddressHoldsAtMostItsShare) {
  ServerOptions options = Options(60);
  options.admission.max_calls_per_client = 3;
  TestServer server(options);
  ExpectGoodRequestServed(server, 30);
  const v1::PlanToolpathRequest long_plan =
      testing::FileRequest("paper", "long.csv", testing::LongPoseCsv(20'000));
  std::vector<std::unique_ptr<StalledReader>> readers;
  for (int i = 0; i < 3; ++i) readers.push_back(std::make_unique<StalledReader>(server, long_plan));
  ASSERT_TRUE(WaitFor([&] { return server.server().admission().calls() == 3; }, 10));
  auto stub = v1::TrajectoryService::NewStub(server.NewChannel());
  const testing::PlanResult refused =
      testing::Plan(*stub, testing::CellToolpathRequest("paper", "table3"));
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(refused.status.error_message().find("--max-calls-per-client"), std::string::npos)
      << refused.status.error_message();
  // Only this address is at its limit; the server as a whole is not.
  EXPECT_EQ(HealthStatus(server.channel()), 1);
  for (auto& reader : readers) reader->Finish();
}

TEST(SlowClientTest, ARequestBeyondTheMemoryBudgetIsRefusedNamingIt) {
  ServerOptions options = Options(60);
  options.admission.max_memory_bytes = 12 << 20;  // a job's 8 MiB and a small request
  TestServer server(options);
  ExpectGoodRequestServed(server, 30);
  auto stub = v1::TrajectoryService::NewStub(server.NewChannel());
  const testing::PlanResult refused = testing::Plan(
      *stub, testing::FileRequest("paper", "long.csv", testing::LongPoseCsv(200'000)));
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(refused.status.error_message().find("--max-call-memory-mb"), std::string::npos)
      << refused.status.error_message();
  ExpectGoodRequestServed(server, 1.0 * CELLPATH_SLOWDOWN);
}

TEST(SlowClientTest, SixtyFourClientsAtOnceQueueAndAllComplete) {
  TestServer server(Options(60));
  ExpectGoodRequestServed(server, 30);
  const v1::PlanToolpathRequest plan =
      testing::FileRequest("paper", "long.csv", testing::LongPoseCsv(1'000));
  std::vector<std::thread> clients;
  std::vector<grpc::Status> statuses(64);
  std::vector<int> summaries(64, 0);
  for (int i = 0; i < 64; ++i) {
    clients.emplace_back([&, i] {
      auto stub = v1::TrajectoryService::NewStub(server.NewChannel());
      const testing::PlanResult result = testing::Plan(*stub, plan);
      statuses[static_cast<size_t>(i)] = result.status;
      summaries[static_cast<size_t>(i)] = result.summaries;
    });
  }
  for (std::thread& t : clients) t.join();
  for (int i = 0; i < 64; ++i) {
    EXPECT_TRUE(statuses[static_cast<size_t>(i)].ok())
        << statuses[static_cast<size_t>(i)].error_message();
    EXPECT_EQ(summaries[static_cast<size_t>(i)], 1);
  }
}

TEST(SlowClientTest, AnIdleConnectionIsClosedByTheServer) {
  ServerOptions options = Options(60);
  options.connections.max_idle_s = 1;
  TestServer server(options);
  std::shared_ptr<grpc::Channel> channel = server.NewChannel();
  ASSERT_TRUE(
      channel->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(5)));
  EXPECT_EQ(channel->GetState(false), GRPC_CHANNEL_READY);
  // The server sends GOAWAY after a second without calls: the channel leaves READY.
  EXPECT_TRUE(WaitFor([&] { return channel->GetState(false) != GRPC_CHANNEL_READY; },
                      5 * CELLPATH_SLOWDOWN));
  // A new call reconnects.
  ExpectGoodRequestServed(server, 30);
}

}  // namespace
}  // namespace cellpath::server
