#pragma once
// cellpathd assembled: the three services over one cell cache, health checking and (when
// asked for) server reflection, on one listening address with the transport security and
// tokens of credentials.h. main.cc and the server tests start it the same way.

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "server/cell_cache.h"
#include "server/cell_service.h"
#include "server/credentials.h"
#include "server/kinematics_service.h"
#include "server/limits.h"
#include "server/status.h"
#include "server/trajectory_service.h"

namespace cellpath::server {

struct ServerOptions {
  /// host:port to listen on; port 0 picks a free one (see CellpathServer::port()).
  std::string listen = "127.0.0.1:50051";
  /// The cells root: folders with a cell.yaml.
  std::string cells = "cells";
  ServerLimits limits;
  /// Most threads serving calls at once (gRPC resource quota); further calls wait or fail
  /// with RESOURCE_EXHAUSTED.
  int max_threads = 64;
  /// TLS, client certificates, tokens, --insecure and reflection (credentials.h).
  SecurityOptions security;
};

class CellpathServer {
 public:
  /// Builds and starts the server. @returns NotFoundError / InvalidArgumentError for a bad
  /// cells root or bad security options (LoadServerSecurity: files, plaintext beyond
  /// loopback), UnavailableError when the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<CellpathServer>> Start(const ServerOptions& options);
  ~CellpathServer();

  /// The bound port (the one picked for port 0).
  int port() const { return port_; }
  CellCache& cells() { return *cells_; }
  /// Trajectory calls (PlanToolpath, ValidateTrajectory) whose handlers are still running.
  int active_trajectory_calls() const { return trajectory_service_->active_calls(); }
  /// Stops accepting calls, lets in-flight calls finish until `grace` has passed, then
  /// cancels them (their work stops within 100 ms) and returns.
  void Shutdown(std::chrono::milliseconds grace);
  /// Blocks until Shutdown has finished.
  void Wait();

 private:
  CellpathServer() = default;

  std::unique_ptr<CellCache> cells_;
  std::unique_ptr<MessageRoot> message_root_;  // error messages name paths relative to it
  std::shared_ptr<const Authenticator> authenticator_;
  std::unique_ptr<CellServiceImpl> cell_service_;
  std::unique_ptr<TrajectoryServiceImpl> trajectory_service_;
  std::unique_ptr<KinematicsServiceImpl> kinematics_service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

}  // namespace cellpath::server
