// cellpathd end to end on loopback: a real server (CellpathServer, in this process) and the
// generated client stubs.
//   BM_Table3RoundTrip          PlanToolpath of the paper's Table 3 with validation, the whole
//                               stream read: round-trip time per call (p50, p99 counters)
//   BM_DenseCore/<moves>        the same job as the server runs (RunPlanJob, no validation)
//                               in process, samples dropped: the core's speed
//   BM_DenseParse/<moves>       the pose CSV reader alone on that program's text
//   BM_DenseSerialized/<moves>  parse + the job + every chunk converted and serialized: the
//                               server's work without the transport
//   BM_DenseServerUnparsed/<m>  the job through the server, the client counting bytes only
//   BM_DenseServer/moves:<m>/validate:<0|1>
//                               that job through the server (validated or not): the toolpath
//                               sent as pose CSV, every sample streamed back and parsed; peak
//                               RSS of the process
// Build in Release; see bench/README.md for the commands.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include "absl/strings/str_format.h"
#include "bench/dense_path.h"
#include "cellpath/v1/trajectory_service.grpc.pb.h"
#include "core/cell/plan_job.h"
#include "core/cell/prepared_cell.h"
#include "core/toolpath/pose_csv.h"
#include "server/convert/convert.h"
#include "server/server.h"

namespace cellpath {
namespace {

using Clock = std::chrono::steady_clock;

// Peak resident set size of this process [MB] (VmHWM).
double PeakRssMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0;
}

struct Fixture {
  std::unique_ptr<server::CellpathServer> server;
  std::shared_ptr<grpc::Channel> channel;
  std::string error;

  Fixture() {
    server::ServerOptions options;
    options.listen = "127.0.0.1:0";
    options.cells = std::string(CELLPATH_SOURCE_DIR) + "/cells";
    options.limits.max_moves = 1'000'000;
    auto started = server::CellpathServer::Start(options);
    if (!started.ok()) {
      error = std::string(started.status().message());
      return;
    }
    server = std::move(*started);
    grpc::ChannelArguments arguments;
    arguments.SetMaxReceiveMessageSize(64 << 20);
    arguments.SetMaxSendMessageSize(64 << 20);
    channel = grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(server->port()),
                                        grpc::InsecureChannelCredentials(), arguments);
  }
};

Fixture& GetFixture() {
  static Fixture* f = new Fixture;
  return *f;
}

// The dense zig-zag of bench/dense_path.h (2 mm chords at 50 mm/s, 0.05 mm tolerance, as
// motion_bench's BM_Dense10kPlanAndSample) as pose CSV text.
std::string DenseCsv(int moves) {
  std::string csv = "# feed_mm_per_s: 50\n# tolerance_mm: 0.05\n";
  csv.reserve(static_cast<size_t>(moves) * 64);
  for (int i = 0; i <= moves; ++i) {
    const bench::DensePose p = bench::DensePathPose(i, moves, 2.0);
    absl::StrAppendFormat(&csv, "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", p.x_mm, p.y_mm, p.z_mm,
                          p.alpha_deg, p.beta_deg, p.gamma_deg);
  }
  return csv;
}

// PlanToolpath of the dense program on cells/paper, sent as pose CSV file content.
v1::PlanToolpathRequest DenseRequest(int moves, bool validate) {
  v1::PlanToolpathRequest request;
  request.set_cell_id("paper");
  v1::ToolpathFile* file = request.mutable_toolpath_file();
  file->set_file_name("dense.csv");
  file->set_content(DenseCsv(moves));
  request.mutable_options()->set_validate(validate);
  return request;
}

// One PlanToolpath call, the whole stream read; the number of samples received.
int64_t Plan(grpc::Channel* channel, const v1::PlanToolpathRequest& request, std::string* error) {
  auto stub = v1::TrajectoryService::NewStub(
      std::shared_ptr<grpc::Channel>(channel, [](grpc::Channel*) {}));
  grpc::ClientContext context;
  auto reader = stub->PlanToolpath(&context, request);
  v1::PlanToolpathResponse response;
  int64_t samples = 0;
  while (reader->Read(&response)) {
    if (response.has_sample_chunk()) samples += response.sample_chunk().sample_count();
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) *error = status.error_message();
  return samples;
}

// Plans Table 3 once, so that the server has loaded and cached the paper cell.
void WarmUp(Fixture* f) {
  v1::PlanToolpathRequest request;
  request.set_cell_id("paper");
  request.set_cell_toolpath_name("table3");
  std::string error;
  Plan(f->channel.get(), request, &error);
}

void BM_Table3RoundTrip(benchmark::State& state) {
  Fixture& f = GetFixture();
  if (!f.server) return state.SkipWithError(f.error.c_str());
  v1::PlanToolpathRequest request;
  request.set_cell_id("paper");
  request.set_cell_toolpath_name("table3");
  request.mutable_options()->set_validate(true);
  std::string error;
  Plan(f.channel.get(), request, &error);  // loads and caches the cell
  if (!error.empty()) return state.SkipWithError(error.c_str());
  std::vector<double> ms;
  int64_t samples = 0;
  for (auto _ : state) {
    const Clock::time_point start = Clock::now();
    samples = Plan(f.channel.get(), request, &error);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  if (!error.empty()) return state.SkipWithError(error.c_str());
  std::sort(ms.begin(), ms.end());
  const auto percentile = [&](double p) {
    return ms[std::min(ms.size() - 1, static_cast<size_t>(p * static_cast<double>(ms.size())))];
  };
  state.counters["samples"] = static_cast<double>(samples);
  state.counters["p50_ms"] = percentile(0.50);
  state.counters["p99_ms"] = percentile(0.99);
}
BENCHMARK(BM_Table3RoundTrip)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();

// cells/paper, loaded once; null if it does not load.
const core::PreparedCell* PaperCell() {
  static const auto* cell = new absl::StatusOr<std::unique_ptr<const core::PreparedCell>>(
      core::PreparedCell::Load(std::string(CELLPATH_SOURCE_DIR) + "/cells/paper"));
  return cell->ok() ? cell->value().get() : nullptr;
}

// Drops the samples: what the job costs without a consumer.
class NullSink final : public core::PlanJobSink {
 public:
  absl::Status OnPlanned(const core::PlanOutline&, const core::PlanJobSummary&) override {
    return absl::OkStatus();
  }
  absl::Status OnSamples(size_t, std::span<const core::JointSample> samples,
                         std::span<const core::Vector3>,
                         std::span<const core::CornerSummary>) override {
    count += samples.size();
    return absl::OkStatus();
  }
  absl::Status OnEvents(std::span<const core::Event>) override { return absl::OkStatus(); }
  absl::Status OnSummary(const core::PlanJobSummary&) override { return absl::OkStatus(); }
  size_t count = 0;
};

void BM_DenseCore(benchmark::State& state) {
  const int moves = static_cast<int>(state.range(0));
  const core::PreparedCell* cell = PaperCell();
  if (cell == nullptr) return state.SkipWithError("cells/paper did not load");
  const std::string csv = DenseCsv(moves);
  absl::StatusOr<core::Toolpath> toolpath = core::ParsePoseCsv(csv, "dense.csv");
  if (!toolpath.ok()) return state.SkipWithError(std::string(toolpath.status().message()).c_str());
  core::PlanJobOptions options;
  options.validate = false;
  options.max_samples = 4'000'000;
  size_t samples = 0;
  {
    NullSink warm_up;  // one untimed run, as BM_DenseServer does
    (void)core::RunPlanJob(*cell, *toolpath, options, core::Interrupt{}, &warm_up);
  }
  for (auto _ : state) {
    NullSink sink;
    const absl::Status s = core::RunPlanJob(*cell, *toolpath, options, core::Interrupt{}, &sink);
    if (!s.ok()) return state.SkipWithError(std::string(s.message()).c_str());
    samples += sink.count;
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.counters["peak_rss_mb"] = PeakRssMb();
}
BENCHMARK(BM_DenseCore)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond)->UseRealTime();

// The pose CSV reader alone on the dense program's text.
void BM_DenseParse(benchmark::State& state) {
  const std::string csv = DenseCsv(static_cast<int>(state.range(0)));
  size_t poses = 0;
  for (auto _ : state) {
    absl::StatusOr<core::Toolpath> toolpath = core::ParsePoseCsv(csv, "dense.csv");
    if (!toolpath.ok())
      return state.SkipWithError(std::string(toolpath.status().message()).c_str());
    poses += toolpath->waypoints.size();
  }
  state.counters["poses_per_s"] =
      benchmark::Counter(static_cast<double>(poses), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DenseParse)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond)->UseRealTime();

// Converts every chunk to its response message (one message reused, as the server does) and
// serializes it: what the server adds to the core before the transport.
class SerializingSink final : public core::PlanJobSink {
 public:
  absl::Status OnPlanned(const core::PlanOutline&, const core::PlanJobSummary&) override {
    return absl::OkStatus();
  }
  absl::Status OnSamples(size_t first, std::span<const core::JointSample> samples,
                         std::span<const core::Vector3> positions,
                         std::span<const core::CornerSummary> corners) override {
    server::convert::ToProto(first, samples, positions, corners, message_.mutable_sample_chunk());
    message_.SerializeToString(&bytes_);
    count += samples.size();
    size += bytes_.size();
    return absl::OkStatus();
  }
  absl::Status OnEvents(std::span<const core::Event>) override { return absl::OkStatus(); }
  absl::Status OnSummary(const core::PlanJobSummary&) override { return absl::OkStatus(); }
  size_t count = 0, size = 0;

 private:
  v1::PlanToolpathResponse message_;
  std::string bytes_;
};

// The server's work without the transport: parse the CSV, run the job, convert and
// serialize every chunk. BM_DenseServer minus this is what gRPC and the client cost.
void BM_DenseSerialized(benchmark::State& state) {
  const core::PreparedCell* cell = PaperCell();
  if (cell == nullptr) return state.SkipWithError("cells/paper did not load");
  const std::string csv = DenseCsv(static_cast<int>(state.range(0)));
  core::PlanJobOptions options;
  options.validate = false;
  options.max_samples = 4'000'000;
  size_t samples = 0, bytes = 0;
  for (auto _ : state) {
    absl::StatusOr<core::Toolpath> toolpath = core::ParsePoseCsv(csv, "dense.csv");
    if (!toolpath.ok())
      return state.SkipWithError(std::string(toolpath.status().message()).c_str());
    SerializingSink sink;
    const absl::Status s = core::RunPlanJob(*cell, *toolpath, options, core::Interrupt{}, &sink);
    if (!s.ok()) return state.SkipWithError(std::string(s.message()).c_str());
    samples += sink.count;
    bytes += sink.size;
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.counters["bytes_per_sample"] = static_cast<double>(bytes) / static_cast<double>(samples);
}
BENCHMARK(BM_DenseSerialized)->Arg(10'000)->Unit(benchmark::kMillisecond)->UseRealTime();

// BM_DenseServer with a client that counts the response bytes instead of parsing them (a
// generic stub): the server and the transport alone.
void BM_DenseServerUnparsed(benchmark::State& state) {
  Fixture& f = GetFixture();
  if (!f.server) return state.SkipWithError(f.error.c_str());
  const v1::PlanToolpathRequest request = DenseRequest(static_cast<int>(state.range(0)), false);
  const std::string serialized = request.SerializeAsString();
  WarmUp(&f);
  grpc::GenericStub stub(f.channel);
  size_t bytes = 0;
  bool ok = true;
  for (auto _ : state) {
    grpc::ClientContext context;
    grpc::CompletionQueue queue;
    const auto step = [&](auto&& start) {
      void* tag = nullptr;
      start(&tag);
      return queue.Next(&tag, &ok) && ok;
    };
    grpc::Slice slice(serialized);
    grpc::ByteBuffer sent(&slice, 1);
    std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call =
        stub.PrepareCall(&context, "/cellpath.v1.TrajectoryService/PlanToolpath", &queue);
    step([&](void* tag) { call->StartCall(tag); });
    step([&](void* tag) { call->Write(sent, tag); });
    step([&](void* tag) { call->WritesDone(tag); });
    grpc::ByteBuffer received;
    while (step([&](void* tag) { call->Read(&received, tag); })) bytes += received.Length();
    grpc::Status status;
    step([&](void* tag) { call->Finish(&status, tag); });
    if (!status.ok()) return state.SkipWithError(status.error_message().c_str());
  }
  state.counters["bytes_per_call"] =
      static_cast<double>(bytes) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DenseServerUnparsed)->Arg(10'000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DenseServer(benchmark::State& state) {
  Fixture& f = GetFixture();
  if (!f.server) return state.SkipWithError(f.error.c_str());
  const v1::PlanToolpathRequest request =
      DenseRequest(static_cast<int>(state.range(0)), state.range(1) != 0);
  int64_t samples = 0;
  std::string error;
  WarmUp(&f);
  // One untimed call of this size first: a long-running server has grown its heap and the
  // connection its HTTP/2 flow-control window (BDP probing) before; the first calls of a
  // fresh process run 20-40 % slower while both grow.
  Plan(f.channel.get(), request, &error);
  for (auto _ : state) samples += Plan(f.channel.get(), request, &error);
  if (!error.empty()) return state.SkipWithError(error.c_str());
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.counters["peak_rss_mb"] = PeakRssMb();
}
BENCHMARK(BM_DenseServer)
    ->ArgNames({"moves", "validate"})
    ->ArgsProduct({{10'000, 100'000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// A 50 ms deadline on a 100,000-move plan (which would take seconds): when the client gets
// DEADLINE_EXCEEDED and when the server's handler has stopped, from the call's start.
void BM_DeadlineStop(benchmark::State& state) {
  Fixture& f = GetFixture();
  if (!f.server) return state.SkipWithError(f.error.c_str());
  const v1::PlanToolpathRequest request = DenseRequest(100'000, true);
  std::string error;
  WarmUp(&f);
  std::vector<double> returned_ms, idle_ms;
  auto stub = v1::TrajectoryService::NewStub(f.channel);
  for (auto _ : state) {
    const Clock::time_point start = Clock::now();
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(50));
    auto reader = stub->PlanToolpath(&context, request);
    v1::PlanToolpathResponse response;
    while (reader->Read(&response)) {
    }
    const grpc::Status status = reader->Finish();
    returned_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    while (f.server->active_trajectory_calls() > 0) std::this_thread::yield();
    idle_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    if (status.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED) {
      return state.SkipWithError(
          ("expected DEADLINE_EXCEEDED, got " + status.error_message()).c_str());
    }
  }
  std::sort(returned_ms.begin(), returned_ms.end());
  std::sort(idle_ms.begin(), idle_ms.end());
  state.counters["returned_p50_ms"] = returned_ms[returned_ms.size() / 2];
  state.counters["returned_max_ms"] = returned_ms.back();
  state.counters["handler_stopped_p50_ms"] = idle_ms[idle_ms.size() / 2];
  state.counters["handler_stopped_max_ms"] = idle_ms.back();
}
BENCHMARK(BM_DeadlineStop)->Unit(benchmark::kMillisecond)->Iterations(20)->UseRealTime();

}  // namespace
}  // namespace cellpath
