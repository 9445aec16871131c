#pragma once
// cellpath.v1.TrajectoryService on gRPC's callback API: PlanToolpath (server streaming, a
// PlanToolpathCall) and ValidateTrajectory (client streaming, a ValidateTrajectoryCall).

#include <grpcpp/grpcpp.h>

#include "cellpath/v1/trajectory_service.grpc.pb.h"
#include "server/server_call.h"

namespace cellpath::server {

class TrajectoryServiceImpl final : public v1::TrajectoryService::CallbackService {
 public:
  explicit TrajectoryServiceImpl(CallEnv* env) : env_(env) {}
  // The generated base keeps the sync-API signatures beside the callback ones.
  using v1::TrajectoryService::CallbackService::PlanToolpath;
  using v1::TrajectoryService::CallbackService::ValidateTrajectory;

  grpc::ServerWriteReactor<v1::PlanToolpathResponse>* PlanToolpath(
      grpc::CallbackServerContext* context, const v1::PlanToolpathRequest* request) override;
  grpc::ServerReadReactor<v1::ValidateTrajectoryRequest>* ValidateTrajectory(
      grpc::CallbackServerContext* context, v1::ValidateTrajectoryResponse* response) override;

 private:
  CallEnv* env_;
};

}  // namespace cellpath::server
