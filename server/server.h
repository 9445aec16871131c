#pragma once
// cellpathd assembled: the three services over one cell cache, a scheduler of worker
// threads, admission and the call monitor, health checking and (when asked for) server
// reflection, on one listening address with the transport security and tokens of
// credentials.h. main.cc and the server tests start it the same way.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "core/scene/mesh_sandbox.h"
#include "server/admission.h"
#include "server/cell_cache.h"
#include "server/cell_service.h"
#include "server/credentials.h"
#include "server/kinematics_service.h"
#include "server/limits.h"
#include "server/scheduler.h"
#include "server/server_call.h"
#include "server/status.h"
#include "server/trajectory_service.h"

namespace cellpath::server {

/// How the server treats its connections (HTTP/2 and TCP), in seconds.
struct ConnectionOptions {
  /// A connection with no call for this long is closed (clients reconnect on their next call).
  double max_idle_s = 300;
  /// A connection is asked to close after this long (its calls get max_request_s to end).
  double max_age_s = 7200;
  /// The server pings a quiet connection this often, and drops it when a ping is not
  /// answered within keepalive_timeout_s: a vanished client's calls end.
  double keepalive_s = 60;
  double keepalive_timeout_s = 20;
  /// Most calls at once on one connection (HTTP/2 streams); a client's further calls wait.
  int max_streams = 128;
};

struct ServerOptions {
  /// host:port to listen on; port 0 picks a free one (see CellpathServer::port()).
  std::string listen = "127.0.0.1:50051";
  /// The cells root: folders with a cell.yaml.
  std::string cells = "cells";
  ServerLimits limits;
  AdmissionLimits admission;
  CellCacheOptions cell_cache;
  ConnectionOptions connections;
  /// Worker threads for the calls' work (0: the machine's hardware threads, at least 2).
  int workers = 0;
  /// TLS, client certificates, tokens, --insecure and reflection (credentials.h).
  SecurityOptions security;
  /// The mesh parser's worker executable (core/scene/mesh_sandbox.h), which parses every mesh,
  /// the cells' and the requests'; empty: core::DefaultMeshWorkerPath() (beside this
  /// executable, else the build tree's).
  std::string mesh_worker;
  /// Its limits per mesh (memory, CPU, wall clock) and the most workers at once.
  core::MeshSandboxLimits mesh_limits;
  /// Cells to load at start (cellpathd --preload), by id; with preload_all, every cell of
  /// the root (as listed then). Health reports NOT_SERVING until each of their loads has
  /// ended (loaded or failed); calls are served meanwhile, and wait for a cell still
  /// loading as they always do.
  std::vector<std::string> preload;
  bool preload_all = false;
};

/// What a preload did (CellpathServer::WaitForPreload).
struct PreloadReport {
  int requested = 0;                 ///< cells asked for (all: the cells of the root then)
  int loaded = 0;                    ///< loads that ended well
  std::vector<absl::Status> errors;  ///< the others' errors (each names its cell)
  double seconds = 0;                ///< from Start until the last load ended
  int resident = 0;                  ///< cells loaded once all had ended (the memory budget)
  std::size_t memory_bytes = 0;      ///< their estimated memory [bytes] (CellCache)
};

class CellpathServer {
 public:
  /// Builds and starts the server. @returns NotFoundError / InvalidArgumentError for a bad
  /// cells root or bad security options (LoadServerSecurity: files, plaintext beyond
  /// loopback), MeshSandbox::Create's errors for a missing or broken mesh worker,
  /// UnavailableError when the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<CellpathServer>> Start(const ServerOptions& options);
  ~CellpathServer();

  /// The bound port (the one picked for port 0).
  int port() const { return port_; }
  CellCache& cells() { return *cells_; }
  const core::MeshSandbox& mesh_sandbox() const { return *mesh_sandbox_; }
  /// Calls in flight (admitted or refused), until gRPC is done with them (OnDone).
  int active_calls() const { return env_.calls.load(); }
  int active_trajectory_calls() const { return active_calls(); }
  const Admission& admission() const { return *admission_; }
  const Scheduler& scheduler() const { return *scheduler_; }
  /// Stops accepting calls, lets in-flight calls finish until `grace` has passed, then
  /// cancels them (their work stops within 100 ms), stops the cell loads and the workers,
  /// and returns.
  void Shutdown(std::chrono::milliseconds grace);
  /// Blocks until Shutdown has finished.
  void Wait();
  /// Blocks until the preload (ServerOptions::preload) has ended, and says what it did
  /// (nothing requested: at once, an empty report). Health turns SERVING then, unless a
  /// budget of admission is full.
  PreloadReport WaitForPreload();
  /// True while preloaded cells are still loading.
  bool preloading() const;

 private:
  CellpathServer() = default;
  // Health follows admission and the preload: NOT_SERVING while a budget is full, while
  // preloaded cells load, or once shutting down.
  void SetServing(bool serving);
  void UpdateHealthLocked();  // health_mutex_ held
  void StartPreload(const ServerOptions& options, std::chrono::steady_clock::time_point start);
  void PreloadEnded(const absl::Status* status);  // null: the count of StartPreload's loop

  CallEnv env_;
  std::unique_ptr<core::MeshSandbox> mesh_sandbox_;  // outlives everything that parses meshes
  std::unique_ptr<CellCache> cells_;
  std::unique_ptr<MessageRoot> message_root_;  // error messages name paths relative to it
  std::shared_ptr<const Authenticator> authenticator_;
  std::unique_ptr<Scheduler> scheduler_;
  std::unique_ptr<Scheduler> parsers_;
  std::unique_ptr<Admission> admission_;
  std::unique_ptr<CallMonitor> monitor_;
  std::unique_ptr<CellServiceImpl> cell_service_;
  std::unique_ptr<TrajectoryServiceImpl> trajectory_service_;
  std::unique_ptr<KinematicsServiceImpl> kinematics_service_;
  std::unique_ptr<grpc::Server> server_;
  mutable std::mutex health_mutex_;
  std::condition_variable preload_done_;
  bool shutting_down_ = false;  // guarded by health_mutex_, as the four below
  bool admission_full_ = false;
  int preload_pending_ = 0;
  PreloadReport preload_;
  std::chrono::steady_clock::time_point preload_start_;
  std::once_flag shutdown_once_;
  int port_ = 0;
};

}  // namespace cellpath::server
