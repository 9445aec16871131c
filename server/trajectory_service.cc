#include "server/trajectory_service.h"

#include "server/plan_toolpath_call.h"
#include "server/validate_trajectory_call.h"

namespace cellpath::server {

grpc::ServerWriteReactor<v1::PlanToolpathResponse>* TrajectoryServiceImpl::PlanToolpath(
    grpc::CallbackServerContext* context, const v1::PlanToolpathRequest* request) {
  return PlanToolpathCall::Start(env_, context, request);
}

grpc::ServerReadReactor<v1::ValidateTrajectoryRequest>* TrajectoryServiceImpl::ValidateTrajectory(
    grpc::CallbackServerContext* context, v1::ValidateTrajectoryResponse* response) {
  return ValidateTrajectoryCall::Start(env_, context, response);
}

}  // namespace cellpath::server
