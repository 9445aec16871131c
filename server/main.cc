// cellpathd: the cellpath gRPC server.
//
//   cellpathd [--listen 127.0.0.1:50051] [--cells cells/] [security...] [limits...]
//
// Serves cellpath.v1 (CellService, TrajectoryService, KinematicsService) with health checking
// and, with --reflection, server reflection. Listens on loopback unless --listen names another
// address, which needs TLS (--tls-cert, --tls-key) or --insecure. --tls-client-ca requires
// client certificates, --token-file bearer tokens on every cellpath.v1 call (health checking
// needs none).
// SIGTERM or SIGINT stops accepting calls, lets in-flight calls finish for --drain-s seconds,
// cancels what is left and exits 0.

#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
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
    "usage: cellpathd [--listen HOST:PORT] [--cells DIR] [security...] [limits...]\n"
    "  --listen HOST:PORT   address to serve on (default 127.0.0.1:50051; port 0: any free).\n"
    "                       Beyond loopback (127.0.0.0/8, [::1], localhost) it needs TLS or\n"
    "                       --insecure\n"
    "  --cells DIR          cells root: folders with a cell.yaml (default cells)\n"
    "security:\n"
    "  --tls-cert FILE      PEM certificate chain: serve TLS (with --tls-key)\n"
    "  --tls-key FILE       PEM private key of --tls-cert (unencrypted)\n"
    "  --tls-client-ca FILE PEM CA certificates: require client certificates they sign (mTLS)\n"
    "  --token-file FILE    bearer tokens, one per line ('#' comments): every cellpath.v1 call\n"
    "                       must send 'authorization: Bearer TOKEN' (health checks need none)\n"
    "  --insecure           serve plaintext beyond loopback (no TLS): anyone on the network\n"
    "                       can read and send calls\n"
    "  --reflection         serve gRPC server reflection (off by default)\n"
    "requests:\n"
    "  --max-message-mb N   largest request message (default 64)\n"
    "  --max-moves N        most toolpath moves per request (default 1000000)\n"
    "  --max-planned-samples N  most samples a PlanToolpath may plan (default 50000000:\n"
    "                       55 h at 4 ms; the server holds none of them)\n"
    "  --max-samples N      most joint samples a ValidateTrajectory may send (default\n"
    "                       10000000; validated as they arrive, not held)\n"
    "  --max-events N       most events in a ValidateTrajectory answer (default 10000)\n"
    "  --max-request-s S    longest a request may run, whatever its deadline (default 600)\n"
    "  --stall-s S          a stream whose client neither reads nor sends for S seconds\n"
    "                       is cancelled (default 30)\n"
    "load:\n"
    "  --workers N          threads for the calls' work (default: hardware threads, >= 2)\n"
    "  --max-calls N        most calls in flight; more are RESOURCE_EXHAUSTED (default 256)\n"
    "  --max-calls-per-client N  most calls in flight from one client address (default 128)\n"
    "  --max-call-memory-mb N    most memory the calls in flight may hold (default 4096)\n"
    "cells:\n"
    "  --cell-cache-mb N    memory for loaded cells, least recently used unloaded first\n"
    "                       (default 2048)\n"
    "  --cell-load-s S      longest a cell's load may take (default 120)\n"
    "  --preload all|ID[,ID...]  load these cells (all: every cell) at start; health is\n"
    "                       NOT_SERVING until their loads have ended\n"
    "connections:\n"
    "  --max-connection-idle-s S  close a connection idle this long (default 300)\n"
    "  --max-connection-age-s S   ask a connection to close after this long (default 7200)\n"
    "  --keepalive-s S      ping quiet connections this often, drop unanswered (default 60)\n"
    "  --drain-s S          on SIGTERM/SIGINT, time in-flight calls get to finish (default 10)\n"
    "meshes (every mesh, a cell's or a request's, is parsed in a worker process):\n"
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
  double max_message_mb = 64, max_moves = 1e6, max_planned_samples = 5e7, max_samples = 1e7;
  double max_events = 1e4, max_request_s = 600, stall_s = 30;
  double workers = 0, max_calls = 256, max_calls_per_client = 128, max_call_memory_mb = 4096;
  double cell_cache_mb = 2048, cell_load_s = 120;
  double max_idle_s = 300, max_age_s = 7200, keepalive_s = 60;
  double mesh_memory_mb = 2048, mesh_cpu_s = 30, mesh_workers = 2;
  const std::map<std::string, std::tuple<double*, double, double>> numbers = {
      {"--max-message-mb", {&max_message_mb, 1, 2000}},
      {"--max-moves", {&max_moves, 1, 1e8}},
      {"--max-planned-samples", {&max_planned_samples, 1, 1e12}},
      {"--max-samples", {&max_samples, 1, 1e10}},
      {"--max-events", {&max_events, 1, 1e7}},
      {"--max-request-s", {&max_request_s, 0.001, 1e7}},
      {"--stall-s", {&stall_s, 0.1, 1e6}},
      {"--workers", {&workers, 1, 1024}},
      {"--max-calls", {&max_calls, 1, 1e6}},
      {"--max-calls-per-client", {&max_calls_per_client, 1, 1e6}},
      {"--max-call-memory-mb", {&max_call_memory_mb, 16, 1e7}},
      {"--cell-cache-mb", {&cell_cache_mb, 1, 1e7}},
      {"--cell-load-s", {&cell_load_s, 0.1, 1e6}},
      {"--max-connection-idle-s", {&max_idle_s, 1, 1e7}},
      {"--max-connection-age-s", {&max_age_s, 1, 1e7}},
      {"--keepalive-s", {&keepalive_s, 1, 1e6}},
      {"--drain-s", {&drain_s, 0, 3600}},
      {"--mesh-memory-mb", {&mesh_memory_mb, 64, 1 << 20}},
      {"--mesh-cpu-s", {&mesh_cpu_s, 1, 3600}},
      {"--mesh-workers", {&mesh_workers, 1, 256}}};
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (flag == "--insecure" || flag == "--reflection") {
      (flag == "--insecure" ? options.security.insecure : options.security.reflection) = true;
      continue;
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
    } else if (flag == "--preload") {
      if (value == "all") {
        options.preload_all = true;
      } else {
        std::size_t begin = 0;
        while (begin <= value.size()) {
          const std::size_t end = std::min(value.find(',', begin), value.size());
          const std::string id = value.substr(begin, end - begin);
          if (id.empty()) {
            std::fprintf(stderr, "cellpathd: --preload: an empty cell id in '%s'\n%s",
                         value.c_str(), kUsage);
            return 2;
          }
          options.preload.push_back(id);
          begin = end + 1;
        }
      }
    } else if (flag == "--mesh-worker") {
      options.mesh_worker = value;
    } else if (flag == "--tls-cert") {
      options.security.tls_cert = value;
    } else if (flag == "--tls-key") {
      options.security.tls_key = value;
    } else if (flag == "--tls-client-ca") {
      options.security.tls_client_ca = value;
    } else if (flag == "--token-file") {
      options.security.token_file = value;
    } else if (auto it = numbers.find(flag); it != numbers.end()) {
      auto [out, low, high] = it->second;
      if (!ParseNumber(flag, value, low, high, out)) return 2;
    } else {
      std::fprintf(stderr, "cellpathd: unknown option '%s'\n%s", flag.c_str(), kUsage);
      return 2;
    }
  }
  constexpr double kMiB = 1024.0 * 1024.0;
  options.limits.max_message_bytes = static_cast<int>(max_message_mb * kMiB);
  options.limits.max_moves = static_cast<size_t>(max_moves);
  options.limits.max_planned_samples = static_cast<size_t>(max_planned_samples);
  options.limits.max_samples = static_cast<size_t>(max_samples);
  options.limits.max_events = static_cast<int>(max_events);
  options.limits.max_request_s = max_request_s;
  options.limits.stall_s = stall_s;
  options.workers = static_cast<int>(workers);
  options.admission.max_calls = static_cast<int>(max_calls);
  options.admission.max_calls_per_client = static_cast<int>(max_calls_per_client);
  options.admission.max_memory_bytes = static_cast<size_t>(max_call_memory_mb * kMiB);
  options.cell_cache.memory_budget_bytes = static_cast<size_t>(cell_cache_mb * kMiB);
  options.cell_cache.load_budget_s = cell_load_s;
  options.connections.max_idle_s = max_idle_s;
  options.connections.max_age_s = max_age_s;
  options.connections.keepalive_s = keepalive_s;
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
  const cellpath::server::SecurityOptions& security = options.security;
  std::fprintf(stderr, "cellpathd: %s%s%s%s\n",
               security.tls_cert.empty() ? "plaintext (no TLS)" : "TLS",
               security.tls_client_ca.empty() ? "" : ", client certificates required",
               security.token_file.empty() ? ", no token required" : ", bearer token required",
               security.reflection ? ", reflection on" : "");
  if (!security.token_file.empty() && security.tls_cert.empty() &&
      !cellpath::server::IsLoopbackAddress(options.listen)) {
    std::fprintf(stderr,
                 "cellpathd: warning: without TLS the bearer tokens cross the network in "
                 "clear text (--tls-cert, --tls-key)\n");
  }
  for (const std::string& secret : {security.tls_key, security.token_file}) {
    struct stat info;
    if (!secret.empty() && ::stat(secret.c_str(), &info) == 0 && (info.st_mode & S_IROTH) != 0) {
      std::fprintf(stderr, "cellpathd: warning: %s is readable by every user (chmod o-r it)\n",
                   secret.c_str());
    }
  }

  std::thread preload_reporter;
  if (options.preload_all || !options.preload.empty()) {
    preload_reporter = std::thread([&] {
      const cellpath::server::PreloadReport report = (*server)->WaitForPreload();
      std::fprintf(
          stderr,
          "cellpathd: --preload: %d of %d cells loaded in %.2f s; %d resident, %.1f MB "
          "as estimated (--cell-cache-mb %g)%s\n",
          report.loaded, report.requested, report.seconds, report.resident,
          static_cast<double>(report.memory_bytes) / (1024.0 * 1024.0), cell_cache_mb,
          report.resident < report.loaded ? ": the budget holds fewer than were loaded" : "");
      for (const absl::Status& error : report.errors) {
        std::fprintf(stderr, "cellpathd: --preload: %s\n", std::string(error.message()).c_str());
      }
    });
  }
  std::thread waiter([&] {
    int signal = 0;
    sigwait(&signals, &signal);
    std::fprintf(stderr, "cellpathd: %s: draining in-flight calls (up to %g s)\n",
                 signal == SIGTERM ? "SIGTERM" : "SIGINT", drain_s);
    (*server)->Shutdown(std::chrono::milliseconds(static_cast<long long>(drain_s * 1000)));
  });
  (*server)->Wait();
  waiter.join();
  if (preload_reporter.joinable()) preload_reporter.join();
  std::fprintf(stderr, "cellpathd: stopped\n");
  return 0;
}
