#include "server/kinematics_service.h"

#include <optional>

#include "absl/strings/str_cat.h"
#include "server/convert/convert.h"
#include "server/status.h"
#include "server/unary_call.h"

namespace cellpath::server {

grpc::ServerUnaryReactor* KinematicsServiceImpl::SolveInverseKinematics(
    grpc::CallbackServerContext* context, const v1::SolveInverseKinematicsRequest* request,
    v1::SolveInverseKinematicsResponse* response) {
  return UnaryCall::Start(
      env_, context, "SolveInverseKinematics", request->cell_id(),
      [request, response](const std::shared_ptr<const core::PreparedCell>& cell,
                          const core::Interrupt&, RequestLog*) -> grpc::Status {
        if (!request->has_tcp_pose()) {
          return ToGrpcStatus(absl::InvalidArgumentError("tcp_pose is missing"));
        }
        absl::StatusOr<core::Isometry3> X = convert::FromProto(request->tcp_pose(), "tcp_pose");
        if (!X.ok()) return ToGrpcStatus(X.status());
        core::TcpFrame frame = core::TcpFrame::kBase;
        switch (request->frame()) {
          case v1::FRAME_UNSPECIFIED:
          case v1::FRAME_BASE:
            break;
          case v1::FRAME_WORKPIECE:
            frame = core::TcpFrame::kWorkpiece;
            break;
          default:
            return ToGrpcStatus(absl::InvalidArgumentError(
                absl::StrCat("frame must be FRAME_BASE or FRAME_WORKPIECE, got ",
                             v1::Frame_Name(request->frame()))));
        }
        std::optional<core::Isometry3> X_WP;
        if (request->has_workpiece_pose()) {
          absl::StatusOr<core::Isometry3> pose =
              convert::FromProto(request->workpiece_pose(), v1::FRAME_WORLD, "workpiece_pose");
          if (!pose.ok()) return ToGrpcStatus(pose.status());
          X_WP = *pose;
        }
        absl::StatusOr<std::vector<core::TcpSolution>> solutions =
            core::SolveTcpPose(*cell, *X, frame, X_WP);
        if (!solutions.ok()) return ToGrpcStatus(solutions.status());
        for (const core::TcpSolution& s : *solutions) {
          convert::ToProto(s, response->add_solutions());
        }
        const core::IkSolver& ik = cell->ik();
        response->set_solver_kind(convert::ToProto(ik.family()));
        if (!ik.analytic()) response->set_numeric_reason(ik.reason());
        response->set_solver_reason(ik.reason());
        response->set_configurations_defined(ik.has_configurations());
        return grpc::Status::OK;
      });
}

}  // namespace cellpath::server
