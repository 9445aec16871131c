#pragma once
// cellpath.v1.KinematicsService on gRPC's callback API: SolveInverseKinematics, a UnaryCall.

#include <grpcpp/grpcpp.h>

#include "cellpath/v1/kinematics_service.grpc.pb.h"
#include "server/server_call.h"

namespace cellpath::server {

class KinematicsServiceImpl final : public v1::KinematicsService::CallbackService {
 public:
  explicit KinematicsServiceImpl(CallEnv* env) : env_(env) {}
  // The generated base keeps the sync-API signature beside the callback one.
  using v1::KinematicsService::CallbackService::SolveInverseKinematics;

  grpc::ServerUnaryReactor* SolveInverseKinematics(
      grpc::CallbackServerContext* context, const v1::SolveInverseKinematicsRequest* request,
      v1::SolveInverseKinematicsResponse* response) override;

 private:
  CallEnv* env_;
};

}  // namespace cellpath::server
