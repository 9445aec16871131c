#pragma once
// cellpath.v1.KinematicsService on gRPC's callback API: SolveInverseKinematics, a UnaryCall.

#include <grpcpp/grpcpp.h>

#include "cellpath/v1/kinematics_service.grpc.pb.h"
#include "server/server_call.h"

namespace cellpath::server {

class KinematicsServiceImpl final : public v1::KinematicsService::CallbackService {
 public:
  explicit KinematicsServiceImpl(CallEnv* env) : env_(env) {}

  grpc::ServerUnaryReactor* SolveInverseKinematics(
      grpc::CallbackServerContext* context, const v1::SolveInverseKinematicsRequest* request,
      v1::SolveInverseKinematicsResponse* response) override;

 private:
  CallEnv* env_;
};

}  // namespace cellpath::server
