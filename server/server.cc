#include "server/server.h"

#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>

#include <algorithm>
#include <thread>

#include "absl/strings/str_cat.h"

namespace cellpath::server {
namespace {

int Milliseconds(double seconds) {
  return static_cast<int>(std::clamp(seconds * 1000.0, 1.0, 2.0e9));
}

}  // namespace

absl::StatusOr<std::unique_ptr<CellpathServer>> CellpathServer::Start(
    const ServerOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<ServerSecurity> security = LoadServerSecurity(options.security, options.listen);
  if (!security.ok()) return security.status();
  const std::string worker =
      options.mesh_worker.empty() ? core::DefaultMeshWorkerPath() : options.mesh_worker;
  if (worker.empty()) {
    return absl::NotFoundError(
        "no mesh worker: cellpath-mesh-worker is neither beside this executable nor in the "
        "build tree; give its path (--mesh-worker)");
  }
  absl::StatusOr<std::unique_ptr<core::MeshSandbox>> sandbox =
      core::MeshSandbox::Create(worker, options.mesh_limits);
  if (!sandbox.ok()) return sandbox.status();
  CellCacheOptions cache_options = options.cell_cache;
  cache_options.sandbox = sandbox->get();
  absl::StatusOr<std::unique_ptr<CellCache>> cells =
      CellCache::Create(options.cells, cache_options);
  if (!cells.ok()) return cells.status();
  if (!options.preload_all && !options.preload.empty()) {
    const std::vector<std::string> ids = (*cells)->ListIds();
    for (const std::string& id : options.preload) {
      if (!std::binary_search(ids.begin(), ids.end(), id)) {
        return absl::NotFoundError(absl::StrCat(
            "--preload: no cell '", id, "' (a folder with a cell.yaml) under the cells root"));
      }
    }
  }
  std::unique_ptr<CellpathServer> server(new CellpathServer());
  CellpathServer* self = server.get();
  server->mesh_sandbox_ = std::move(*sandbox);
  server->cells_ = std::move(*cells);
  server->message_root_ = std::make_unique<MessageRoot>(server->cells_->root());
  server->authenticator_ = security->authenticator;
  const int workers = options.workers > 0
                          ? options.workers
                          : std::max(2, static_cast<int>(std::thread::hardware_concurrency()));
  server->scheduler_ = std::make_unique<Scheduler>(workers);
  // Requests' meshes wait for a sandboxed parse on threads of their own, as many as the
  // sandbox runs at once: a flood of slow meshes never takes the workers.
  server->parsers_ = std::make_unique<Scheduler>(std::max(1, options.mesh_limits.max_workers));
  server->admission_ = std::make_unique<Admission>(
      options.admission, [self](bool saturated) { self->SetServing(!saturated); });
  server->monitor_ = std::make_unique<CallMonitor>();
  CallEnv& env = server->env_;
  env.cells = server->cells_.get();
  env.scheduler = server->scheduler_.get();
  env.parsers = server->parsers_.get();
  env.mesh_sandbox = server->mesh_sandbox_.get();
  env.admission = server->admission_.get();
  env.monitor = server->monitor_.get();
  env.limits = options.limits;
  env.authenticator = server->authenticator_.get();
  server->cell_service_ = std::make_unique<CellServiceImpl>(&env);
  server->trajectory_service_ = std::make_unique<TrajectoryServiceImpl>(&env);
  server->kinematics_service_ = std::make_unique<KinematicsServiceImpl>(&env);

  // A process-wide switch read when a server is built (health needs no token: probes use it).
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  security->Apply(options.listen, &builder, &server->port_);  // credentials; reflection if asked
  builder.SetMaxReceiveMessageSize(options.limits.max_message_bytes);
  const ConnectionOptions& c = options.connections;
  builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_IDLE_MS, Milliseconds(c.max_idle_s));
  builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS, Milliseconds(c.max_age_s));
  builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
                             Milliseconds(options.limits.max_request_s));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, Milliseconds(c.keepalive_s));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, Milliseconds(c.keepalive_timeout_s));
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  // Clients may ping every 10 s without data; more often is a strike, two strikes close the
  // connection (a ping flood costs the server nothing then).
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 10'000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, 2);
  builder.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS, std::max(1, c.max_streams));
  builder.RegisterService(server->cell_service_.get());
  builder.RegisterService(server->trajectory_service_.get());
  builder.RegisterService(server->kinematics_service_.get());
  server->server_ = builder.BuildAndStart();
  if (server->server_ == nullptr || server->port_ == 0) {
    return absl::UnavailableError(absl::StrCat(
        "cannot listen on ", options.listen,
        security->tls ? " (or gRPC refused --tls-cert / --tls-key, e.g. a key that does not match "
                        "the certificate: its log above says which)"
                      : ""));
  }
  server->StartPreload(options, start);
  return server;
}

CellpathServer::~CellpathServer() {
  if (server_ != nullptr) {
    Shutdown(std::chrono::milliseconds(0));
    server_->Wait();
  }
}

void CellpathServer::SetServing(bool serving) {
  const std::lock_guard lock(health_mutex_);
  admission_full_ = !serving;
  UpdateHealthLocked();
}

void CellpathServer::UpdateHealthLocked() {
  if (shutting_down_ || server_ == nullptr) return;
  if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService()) {
    health->SetServingStatus(!admission_full_ && preload_pending_ == 0);
  }
}

void CellpathServer::StartPreload(const ServerOptions& options,
                                  std::chrono::steady_clock::time_point start) {
  if (options.preload.empty() && !options.preload_all) return;
  const std::vector<std::string> ids = options.preload_all ? cells_->ListIds() : options.preload;
  {
    const std::lock_guard lock(health_mutex_);
    preload_start_ = start;
    preload_.requested = static_cast<int>(ids.size());
    // Each pending load holds one count; the last one below, until every Acquire is made.
    preload_pending_ = preload_.requested + 1;
    UpdateHealthLocked();  // NOT_SERVING while anything is pending
  }
  // The loads run on the cache's loader threads; a callback only counts.
  for (const std::string& id : ids) {
    cells_->Acquire(id, [this](CellCache::Result cell) {
      const absl::Status status = cell.status();
      PreloadEnded(&status);
    });
  }
  PreloadEnded(nullptr);  // the count of the loop itself
}

void CellpathServer::PreloadEnded(const absl::Status* status) {
  const std::lock_guard lock(health_mutex_);
  if (status != nullptr && status->ok()) ++preload_.loaded;
  if (status != nullptr && !status->ok()) preload_.errors.push_back(*status);
  if (--preload_pending_ > 0) return;
  preload_.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - preload_start_).count();
  preload_.resident = cells_->loaded_count();
  preload_.memory_bytes = cells_->memory_bytes();
  UpdateHealthLocked();
  preload_done_.notify_all();
}

PreloadReport CellpathServer::WaitForPreload() {
  std::unique_lock lock(health_mutex_);
  preload_done_.wait(lock, [this] { return preload_pending_ == 0; });
  return preload_;
}

bool CellpathServer::preloading() const {
  const std::lock_guard lock(health_mutex_);
  return preload_pending_ > 0;
}

void CellpathServer::Shutdown(std::chrono::milliseconds grace) {
  std::call_once(shutdown_once_, [&] {
    {
      const std::lock_guard lock(health_mutex_);
      shutting_down_ = true;
      if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService()) {
        health->SetServingStatus(false);
      }
    }
    // Returns once every call is done: at the grace deadline gRPC cancels those left, whose
    // work stops at its next interrupt check.
    server_->Shutdown(std::chrono::system_clock::now() + grace);
    env_.stopping = true;  // tasks still queued for finished calls stop at once
    cells_->Shutdown();    // loads in progress stop, their waiters fail
    scheduler_->Stop();
    parsers_->Stop();
    monitor_.reset();
  });
}

void CellpathServer::Wait() { server_->Wait(); }

}  // namespace cellpath::server
