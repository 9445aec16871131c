#pragma once
// cellpath.v1.KinematicsService: inverse kinematics of a cell's robot.

#include <grpcpp/grpcpp.h>

#include "cellpath/v1/kinematics_service.grpc.pb.h"
#include "server/auth.h"
#include "server/cell_cache.h"

namespace cellpath::server {

class KinematicsServiceImpl final : public v1::KinematicsService::Service {
 public:
  /// `authenticator` (auth.h) checks every call; it outlives the service.
  KinematicsServiceImpl(CellCache* cells, const Authenticator* authenticator)
      : cells_(cells), authenticator_(authenticator) {}

  grpc::Status SolveInverseKinematics(grpc::ServerContext* context,
                                      const v1::SolveInverseKinematicsRequest* request,
                                      v1::SolveInverseKinematicsResponse* response) override;

 private:
  CellCache* cells_;
  const Authenticator* authenticator_;
};

}  // namespace cellpath::server
