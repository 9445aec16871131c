#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>

#include "absl/strings/str_cat.h"

namespace cellpath::server {

absl::StatusOr<std::unique_ptr<CellpathServer>> CellpathServer::Start(
    const ServerOptions& options) {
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
  absl::StatusOr<std::unique_ptr<CellCache>> cells =
      CellCache::Create(options.cells, sandbox->get());
  if (!cells.ok()) return cells.status();
  std::unique_ptr<CellpathServer> server(new CellpathServer());
  server->mesh_sandbox_ = std::move(*sandbox);
  server->cells_ = std::move(*cells);
  server->cell_service_ = std::make_unique<CellServiceImpl>(server->cells_.get());
  server->trajectory_service_ =
      std::make_unique<TrajectoryServiceImpl>(server->cells_.get(), options.limits);
  server->kinematics_service_ = std::make_unique<KinematicsServiceImpl>(server->cells_.get());

  // Both are process-wide switches read when a server is built.
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, grpc::InsecureServerCredentials(), &server->port_);
  builder.SetMaxReceiveMessageSize(options.limits.max_message_bytes);
  grpc::ResourceQuota quota("cellpathd");
  quota.SetMaxThreads(options.max_threads);
  builder.SetResourceQuota(quota);
  builder.RegisterService(server->cell_service_.get());
  builder.RegisterService(server->trajectory_service_.get());
  builder.RegisterService(server->kinematics_service_.get());
  server->server_ = builder.BuildAndStart();
  if (server->server_ == nullptr || server->port_ == 0) {
    return absl::UnavailableError(absl::StrCat("cannot listen on ", options.listen));
  }
  return server;
}

CellpathServer::~CellpathServer() {
  if (server_ != nullptr) {
    server_->Shutdown(std::chrono::system_clock::now());
    server_->Wait();
  }
}

void CellpathServer::Shutdown(std::chrono::milliseconds grace) {
  if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService()) {
    health->SetServingStatus(false);
  }
  server_->Shutdown(std::chrono::system_clock::now() + grace);
}

void CellpathServer::Wait() { server_->Wait(); }

}  // namespace cellpath::server
