// cellpathd: the cellpath gRPC server.
//
//   cellpathd [--listen 127.0.0.1:50051] [--cells cells/] [limits...]
//
// Serves cellpath.v1 (CellService, TrajectoryService, KinematicsService) with health checking
// and server reflection. Listens on loopback unless --listen names another address.
// SIGTERM or SIGINT stops accepting calls, lets in-flight calls finish for --drain-s seconds,
// cancels what is left and exits 0.

#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <thread>
#include <tuple>

#include "absl/strings/numbers.h"
#include "server/server.h"

namespace {

constexpr char kUsage[] =
    "usage: cellpathd [--listen HOST:PORT] [--cells DIR] [--max-message-mb N] [--max-moves N]\n"
    "                 [--max-planned-samples N] [--max-samples N] [--max-events N]\n"
    "                 [--max-request-s S] [--drain-s S]\n"
    "                 [--threads N] [--mesh-worker PATH] [--mesh-memory-mb N] [--mesh-cpu-s S]\n"
    "                 [--mesh-workers N]\n"
    "  --listen HOST:PORT   address to serve on (default 127.0.0.1:50051; port 0: any free)\n"
    "  --cells DIR          cells root: folders with a cell.yaml (default cells)\n"
    "  --max-message-mb N   largest request message (default 64)\n"
    "  --max-moves N        most toolpath moves per request (default 1000000)\n"
    "  --max-planned-samples N  most samples a PlanToolpath may plan (default 50000000:\n"
    "                       55 h at 4 ms; the server holds none of them)\n"
    "  --max-samples N      most joint samples a ValidateTrajectory may send (default\n"
    "                       1000000; they are held)\n"
    "  --max-events N       most events in a ValidateTrajectory answer (default 10000)\n"
    "  --max-request-s S    longest a request may run, whatever its deadline (default 600)\n"
    "  --drain-s S          on SIGTERM/SIGINT, time in-flight calls get to finish (default 10)\n"
    "  --threads N          most calls served at once (default 64)\n"
    "  --mesh-worker PATH   the mesh parser's worker executable (default: cellpath-mesh-worker\n"
    "                       beside cellpathd, else the build tree's)\n"
    "  --mesh-memory-mb N   address space of a mesh parse (default 2048)\n"
    "  --mesh-cpu-s S       CPU time of a mesh parse (default 30; wall clock: twice that)\n"
    "  --mesh-workers N     most mesh parses at once (default 2)\n";

bool ParseNumber(const std::string& flag, const std::string& text, double low, double high,
                 double* value) {
  if (!absl::SimpleAtod(text, value) || !std::isfinite(*value) || *value < low || *value > high) {
    std::fprintf(stderr, "cellpathd: %s must be a number in [%g, %g], got '%s'\n%s", flag.c_str(),
                 low, high, text.c_str(), kUsage);
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  cellpath::server::ServerOptions options;
  double drain_s = 10;
  double max_message_mb = 64, max_moves = 1e6, max_planned_samples = 5e7, max_samples = 1e6;
  double max_events = 1e4;
  double max_request_s = 600, threads = 64;
  double mesh_memory_mb = 2048, mesh_cpu_s = 30, mesh_workers = 2;
  const std::map<std::string, std::tuple<double*, double, double>> numbers = {
      {"--max-message-mb", {&max_message_mb, 1, 2000}},
      {"--max-moves", {&max_moves, 1, 1e8}},
      {"--max-planned-samples", {&max_planned_samples, 1, 1e12}},
      {"--max-samples", {&max_samples, 1, 1e9}},
      {"--max-events", {&max_events, 1, 1e7}},
      {"--max-request-s", {&max_request_s, 0.001, 1e7}},
      {"--drain-s", {&drain_s, 0, 3600}},
      {"--threads", {&threads, 2, 10000}},
      {"--mesh-memory-mb", {&mesh_memory_mb, 64, 1 << 20}},
      {"--mesh-cpu-s", {&mesh_cpu_s, 1, 3600}},
      {"--mesh-workers", {&mesh_workers, 1, 256}}};
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "cellpathd: %s needs a value\n%s", flag.c_str(), kUsage);
      return 2;
    }
    const std::string value = argv[++i];
    if (flag == "--listen") {
      options.listen = value;
    } else if (flag == "--cells") {
      options.cells = value;
    } else if (flag == "--mesh-worker") {
      options.mesh_worker = value;
    } else if (auto it = numbers.find(flag); it != numbers.end()) {
      auto [out, low, high] = it->second;
      if (!ParseNumber(flag, value, low, high, out)) return 2;
    } else {
      std::fprintf(stderr, "cellpathd: unknown option '%s'\n%s", flag.c_str(), kUsage);
      return 2;
    }
  }
  options.limits.max_message_bytes = static_cast<int>(max_message_mb * 1024 * 1024);
  options.limits.max_moves = static_cast<size_t>(max_moves);
  options.limits.max_planned_samples = static_cast<size_t>(max_planned_samples);
  options.limits.max_samples = static_cast<size_t>(max_samples);
  options.limits.max_events = static_cast<int>(max_events);
  options.limits.max_request_s = max_request_s;
  options.max_threads = static_cast<int>(threads);
  options.mesh_limits.address_space_bytes = static_cast<std::uint64_t>(mesh_memory_mb) << 20;
  options.mesh_limits.cpu_seconds = static_cast<int>(mesh_cpu_s);
  options.mesh_limits.timeout =
      std::chrono::milliseconds(static_cast<long long>(2000 * mesh_cpu_s));
  options.mesh_limits.max_workers = static_cast<int>(mesh_workers);

  // Signals go to one thread that waits for them; every other thread (gRPC's included,
  // started later) inherits the blocked mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  absl::StatusOr<std::unique_ptr<cellpath::server::CellpathServer>> server =
      cellpath::server::CellpathServer::Start(options);
  if (!server.ok()) {
    std::fprintf(stderr, "cellpathd: %s\n", std::string(server.status().message()).c_str());
    return 1;
  }
  const std::string host = options.listen.substr(0, options.listen.rfind(':'));
  std::printf("cellpathd: listening on %s:%d, cells root %s, mesh worker %s\n", host.c_str(),
              (*server)->port(), (*server)->cells().root().c_str(),
              (*server)->mesh_sandbox().worker_path().c_str());
  std::fflush(stdout);

  std::thread waiter([&] {
    int signal = 0;
    sigwait(&signals, &signal);
    std::fprintf(stderr, "cellpathd: %s: draining in-flight calls (up to %g s)\n",
                 signal == SIGTERM ? "SIGTERM" : "SIGINT", drain_s);
    (*server)->Shutdown(std::chrono::milliseconds(static_cast<long long>(drain_s * 1000)));
  });
  (*server)->Wait();
  waiter.join();
  std::fprintf(stderr, "cellpathd: stopped\n");
  return 0;
}
