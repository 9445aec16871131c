#pragma once
// cellpathd assembled: the three services over one cell cache, health checking and server
// reflection, on one listening address. main.cc and the server tests start it the same way.

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "core/scene/mesh_sandbox.h"
#include "server/cell_cache.h"
#include "server/cell_service.h"
#include "server/kinematics_service.h"
#include "server/limits.h"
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
  /// The mesh parser's worker executable (core/scene/mesh_sandbox.h), which parses every mesh,
  /// the cells' and the requests'; empty: core::DefaultMeshWorkerPath() (beside this
  /// executable, else the build tree's).
  std::string mesh_worker;
  /// Its limits per mesh (memory, CPU, wall clock) and the most workers at once.
  core::MeshSandboxLimits mesh_limits;
};

class CellpathServer {
 public:
  /// Builds and starts the server. @returns NotFoundError / InvalidArgumentError for a bad
  /// cells root, MeshSandbox::Create's errors for a missing or broken mesh worker,
  /// UnavailableError when the address cannot be bound.
  static absl::StatusOr<std::unique_ptr<CellpathServer>> Start(const ServerOptions& options);
  ~CellpathServer();

  /// The bound port (the one picked for port 0).
  int port() const { return port_; }
  CellCache& cells() { return *cells_; }
  const core::MeshSandbox& mesh_sandbox() const { return *mesh_sandbox_; }
  /// Trajectory calls (PlanToolpath, ValidateTrajectory) whose handlers are still running.
  int active_trajectory_calls() const { return trajectory_service_->active_calls(); }
  /// Stops accepting calls, lets in-flight calls finish until `grace` has passed, then
  /// cancels them (their work stops within 100 ms) and returns.
  void Shutdown(std::chrono::milliseconds grace);
  /// Blocks until Shutdown has finished.
  void Wait();

 private:
  CellpathServer() = default;

  std::unique_ptr<core::MeshSandbox> mesh_sandbox_;  // outlives everything that parses meshes
  std::unique_ptr<CellCache> cells_;
  std::unique_ptr<CellServiceImpl> cell_service_;
  std::unique_ptr<TrajectoryServiceImpl> trajectory_service_;
  std::unique_ptr<KinematicsServiceImpl> kinematics_service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

}  // namespace cellpath::server
