#pragma once
// cellpath.v1.TrajectoryService: PlanToolpath (server streaming) and ValidateTrajectory
// (client streaming), thin adapters over core::RunPlanJob and core::RunValidationJob.

#include <atomic>

#include <grpcpp/grpcpp.h>

#include "absl/status/statusor.h"
#include "cellpath/v1/trajectory_service.grpc.pb.h"
#include "core/toolpath/toolpath.h"
#include "server/auth.h"
#include "server/cell_cache.h"
#include "server/limits.h"

namespace cellpath::server {

class TrajectoryServiceImpl final : public v1::TrajectoryService::Service {
 public:
  /// `authenticator` (auth.h) checks every call; it outlives the service.
  TrajectoryServiceImpl(CellCache* cells, const ServerLimits& limits,
                        const Authenticator* authenticator)
      : cells_(cells), limits_(limits), authenticator_(authenticator) {}

  grpc::Status PlanToolpath(grpc::ServerContext* context, const v1::PlanToolpathRequest* request,
                            grpc::ServerWriter<v1::PlanToolpathResponse>* writer) override;
  grpc::Status ValidateTrajectory(grpc::ServerContext* context,
                                  grpc::ServerReader<v1::ValidateTrajectoryRequest>* reader,
                                  v1::ValidateTrajectoryResponse* response) override;

  /// PlanToolpath and ValidateTrajectory calls running now (their handlers have not returned).
  int active_calls() const { return active_.load(); }

 private:
  // The request's toolpath, parsed (inline poses, file content, a cell toolpath or a path);
  // the readers stop once `interrupt` fires.
  absl::StatusOr<core::Toolpath> LoadToolpath(const core::PreparedCell& cell,
                                              const v1::PlanToolpathRequest& request,
                                              const core::Interrupt& interrupt) const;

  CellCache* cells_;
  ServerLimits limits_;
  const Authenticator* authenticator_;
  std::atomic<int> active_{0};
};

}  // namespace cellpath::server
