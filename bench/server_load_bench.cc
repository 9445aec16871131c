// cellpathd under load: a real cellpathd process on loopback, many clients at once.
//   BM_ConcurrentClients/clients:<n>/moves:<m>
//       n client threads, each on its own channel, send the dense m-move program (bench/
//       dense_path.h, as pose CSV, validated) at the same moment and read every message.
//       Counters: p50_s, p99_s and max_s of the calls' latencies (from the common start to
//       each call's last message), refused (calls not OK: RESOURCE_EXHAUSTED and the rest),
//       server_rss_mb (cellpathd's peak RSS, VmHWM, read after the round), samples.
// One cellpathd per benchmark run (--workers from CELLPATH_BENCH_WORKERS, default the
// server's own default); the cell is loaded by one call before the round.

#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/strings/str_format.h"
#include "bench/dense_path.h"
#include "cellpath/v1/trajectory_service.grpc.pb.h"

namespace cellpath {
namespace {

using Clock = std::chrono::steady_clock;

// cellpathd as a child process on a free loopback port.
class Daemon {
 public:
  explicit Daemon(const std::vector<std::string>& extra) {
    int out[2];
    if (pipe(out) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      const int null = ::open("/dev/null", O_WRONLY);
      dup2(null, STDERR_FILENO);  // one log line per call: not on the benchmark's terminal
      close(out[0]);
      close(out[1]);
      std::vector<std::string> args = {CELLPATHD, "--listen", "127.0.0.1:0", "--cells",
                                       std::string(CELLPATH_SOURCE_DIR) + "/cells"};
      args.insert(args.end(), extra.begin(), extra.end());
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(CELLPATHD, argv.data());
      _exit(127);
    }
    close(out[1]);
    FILE* stdout_file = fdopen(out[0], "r");
    char line[512];
    if (stdout_file != nullptr && std::fgets(line, sizeof line, stdout_file) != nullptr) {
      const std::string text = line;
      const size_t colon = text.find(':', text.find("127.0.0.1"));
      if (colon != std::string::npos) port_ = std::atoi(text.c_str() + colon + 1);
    }
    if (stdout_file != nullptr) std::fclose(stdout_file);
  }
  ~Daemon() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  int port() const { return port_; }
  // Peak RSS of the server process [MB].
  double PeakRssMb() const {
    std::ifstream status("/proc/" + std::to_string(pid_) + "/status");
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
    }
    return 0;
  }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
};

v1::PlanToolpathRequest DenseRequest(int moves) {
  std::string csv = "# feed_mm_per_s: 50\n# tolerance_mm: 0.05\n";
  for (int i = 0; i <= moves; ++i) {
    const bench::DensePose p = bench::DensePathPose(i, moves, 2.0);
    csv += absl::StrFormat("%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", p.x_mm, p.y_mm, p.z_mm, p.alpha_deg,
                           p.beta_deg, p.gamma_deg);
  }
  v1::PlanToolpathRequest request;
  request.set_cell_id("paper");
  request.mutable_toolpath_file()->set_file_name("dense.csv");
  request.mutable_toolpath_file()->set_content(csv);
  request.mutable_options()->set_validate(true);
  return request;
}

std::shared_ptr<grpc::Channel> Channel(int port) {
  grpc::ChannelArguments arguments;
  arguments.SetMaxReceiveMessageSize(-1);
  arguments.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 8 << 20);
  return grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port),
                                   grpc::InsecureChannelCredentials(), arguments);
}

// One call, every message read: its status and the samples it brought.
grpc::Status Call(v1::TrajectoryService::Stub& stub, const v1::PlanToolpathRequest& request,
                  int64_t* samples) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(10));
  std::unique_ptr<grpc::ClientReader<v1::PlanToolpathResponse>> reader =
      stub.PlanToolpath(&context, request);
  v1::PlanToolpathResponse message;
  while (reader->Read(&message)) {
    if (message.has_sample_chunk()) *samples += message.sample_chunk().sample_count();
  }
  return reader->Finish();
}

void BM_ConcurrentClients(benchmark::State& state) {
  const int clients = static_cast<int>(state.range(0));
  const int moves = static_cast<int>(state.range(1));
  std::vector<std::string> flags;
  if (const char* workers = std::getenv("CELLPATH_BENCH_WORKERS")) {
    flags = {"--workers", workers};
  }
  Daemon daemon(flags);
  if (daemon.port() == 0) {
    state.SkipWithError("cellpathd did not start");
    return;
  }
  const v1::PlanToolpathRequest request = DenseRequest(moves);
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  std::vector<std::unique_ptr<v1::TrajectoryService::Stub>> stubs;
  for (int i = 0; i < clients; ++i) {
    channels.push_back(Channel(daemon.port()));
    channels.back()->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(10));
    stubs.push_back(v1::TrajectoryService::NewStub(channels.back()));
  }
  int64_t warm = 0;
  if (!Call(*stubs[0], request, &warm).ok()) {  // loads the cell
    state.SkipWithError("the warm-up call failed");
    return;
  }
  std::vector<double> latencies;
  int refused = 0;
  int64_t samples = 0;
  for (auto _ : state) {
    std::vector<double> seconds(static_cast<size_t>(clients));
    std::vector<grpc::Status> statuses(static_cast<size_t>(clients));
    std::vector<int64_t> counts(static_cast<size_t>(clients), 0);
    std::atomic<int> ready{0};
    std::atomic<bool> go{false};
    Clock::time_point start;
    std::vector<std::thread> threads;
    for (int i = 0; i < clients; ++i) {
      threads.emplace_back([&, i] {
        ++ready;
        while (!go.load()) std::this_thread::yield();
        statuses[static_cast<size_t>(i)] =
            Call(*stubs[static_cast<size_t>(i)], request, &counts[static_cast<size_t>(i)]);
        seconds[static_cast<size_t>(i)] =
            std::chrono::duration<double>(Clock::now() - start).count();
      });
    }
    while (ready.load() < clients) std::this_thread::yield();
    start = Clock::now();
    go = true;
    for (std::thread& t : threads) t.join();
    for (int i = 0; i < clients; ++i) {
      if (!statuses[static_cast<size_t>(i)].ok()) ++refused;
      latencies.push_back(seconds[static_cast<size_t>(i)]);
      samples += counts[static_cast<size_t>(i)];
    }
  }
  std::sort(latencies.begin(), latencies.end());
  const auto at = [&](double q) {
    return latencies[std::min(latencies.size() - 1, static_cast<size_t>(q * latencies.size()))];
  };
  state.counters["p50_s"] = at(0.50);
  state.counters["p99_s"] = at(0.99);
  state.counters["max_s"] = latencies.back();
  state.counters["refused"] = refused;
  state.counters["samples"] =
      static_cast<double>(samples) / static_cast<double>(state.iterations());
  state.counters["server_rss_mb"] = daemon.PeakRssMb();
}
BENCHMARK(BM_ConcurrentClients)
    ->ArgsProduct({{64, 128}, {10'000}})
    ->ArgNames({"clients", "moves"})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace cellpath
