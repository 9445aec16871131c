#include "server/server.h"

#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>

#include "absl/strings/str_cat.h"

namespace cellpath::server {

absl::StatusOr<std::unique_ptr<CellpathServer>> CellpathServer::Start(
    const ServerOptions& options) {
  absl::StatusOr<ServerSecurity> security = LoadServerSecurity(options.security, options.listen);
  if (!security.ok()) return security.status();
  absl::StatusOr<std::unique_ptr<CellCache>> cells = CellCache::Create(options.cells);
  if (!cells.ok()) return cells.status();
  std::unique_ptr<CellpathServer> server(new CellpathServer());
  server->cells_ = std::move(*cells);
  server->message_root_ = std::make_unique<MessageRoot>(server->cells_->root());
  server->authenticator_ = security->authenticator;
  const Authenticator* authenticator = server->authenticator_.get();
  server->cell_service_ = std::make_unique<CellServiceImpl>(server->cells_.get(), authenticator);
  server->trajectory_service_ =
      std::make_unique<TrajectoryServiceImpl>(server->cells_.get(), options.limits, authenticator);
  server->kinematics_service_ =
      std::make_unique<KinematicsServiceImpl>(server->cells_.get(), authenticator);

  // A process-wide switch read when a server is built (health needs no token: probes use it).
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  security->Apply(options.listen, &builder, &server->port_);  // credentials; reflection if asked
  builder.SetMaxReceiveMessageSize(options.limits.max_message_bytes);
  grpc::ResourceQuota quota("cellpathd");
  quota.SetMaxThreads(options.max_threads);
  builder.SetResourceQuota(quota);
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
