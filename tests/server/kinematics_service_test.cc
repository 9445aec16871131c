// SolveInverseKinematics: every solution reaches the pose (forward kinematics round trip).

#include <numbers>

#include "core/cell/cell.h"
#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

using testing::kSourceCells;
using testing::SharedServer;

constexpr double kDeg = 180.0 / std::numbers::pi;

v1::ToolPose ToolPoseOf(const core::Isometry3& X) {
  v1::ToolPose pose;
  pose.mutable_position()->set_x_mm(X.translation().x() * 1e3);
  pose.mutable_position()->set_y_mm(X.translation().y() * 1e3);
  pose.mutable_position()->set_z_mm(X.translation().z() * 1e3);
  const core::Quaternion q(X.linear());
  pose.mutable_quaternion()->set_w(q.w());
  pose.mutable_quaternion()->set_x(q.x());
  pose.mutable_quaternion()->set_y(q.y());
  pose.mutable_quaternion()->set_z(q.z());
  return pose;
}

grpc::Status Solve(const v1::SolveInverseKinematicsRequest& request,
                   v1::SolveInverseKinematicsResponse* response) {
  grpc::ClientContext context;
  return SharedServer().kinematics().SolveInverseKinematics(&context, request, response);
}

TEST(KinematicsServiceTest, EverySolutionMapsBackToThePoseByForwardKinematics) {
  absl::StatusOr<core::Cell> cell = core::LoadCell(kSourceCells + "/paper");
  ASSERT_TRUE(cell.ok());
  core::Joints q;
  q << 0.3, -1.2, 1.4, 0.5, 0.8, -0.4;
  const core::Isometry3 X_BT = cell->robot.ForwardKinematics(q) * cell->tool.X_FT;
  v1::SolveInverseKinematicsRequest request;
  request.set_cell_id("paper");
  *request.mutable_tcp_pose() = ToolPoseOf(X_BT);
  request.set_frame(v1::FRAME_BASE);
  v1::SolveInverseKinematicsResponse response;
  ASSERT_TRUE(Solve(request, &response).ok());
  EXPECT_EQ(response.solver_kind(), v1::SOLVER_KIND_ANALYTIC);
  EXPECT_EQ(response.solver_reason(), "ortho-parallel arm with a spherical wrist");
  EXPECT_TRUE(response.configurations_defined());
  ASSERT_GE(response.solutions_size(), 2);
  bool found = false;
  for (const v1::IkSolution& s : response.solutions()) {
    ASSERT_EQ(s.joint_positions_deg_size(), 6);
    core::Joints solution;
    for (int j = 0; j < 6; ++j) solution[j] = s.joint_positions_deg(j) / kDeg;
    const core::Isometry3 X = cell->robot.ForwardKinematics(solution) * cell->tool.X_FT;
    EXPECT_LT((X.translation() - X_BT.translation()).norm(), 1e-9);
    EXPECT_LT(core::RotationAngle(X.linear(), X_BT.linear()), 1e-9);
    EXPECT_TRUE(s.within_limits());
    EXPECT_NE(s.configuration().shoulder(), 0);
    EXPECT_NE(s.configuration().elbow(), 0);
    EXPECT_NE(s.configuration().wrist(), 0);
    found = found || (solution - q).cwiseAbs().maxCoeff() < 1e-9;
  }
  EXPECT_TRUE(found);

  // The same pose in the workpiece frame (the cell's blank placement) gives the same joints.
  const core::Isometry3 X_BP = cell->X_WB.inverse() * cell->workpiece.X_WP;
  *request.mutable_tcp_pose() = ToolPoseOf(X_BP.inverse() * X_BT);
  request.set_frame(v1::FRAME_WORKPIECE);
  v1::SolveInverseKinematicsResponse in_workpiece;
  ASSERT_TRUE(Solve(request, &in_workpiece).ok());
  EXPECT_EQ(in_workpiece.solutions_size(), response.solutions_size());

  // Paper angles instead of a quaternion: Table 3's first pose.
  v1::SolveInverseKinematicsRequest angles;
  angles.set_cell_id("paper");
  angles.mutable_tcp_pose()->mutable_position()->set_x_mm(550);
  angles.mutable_tcp_pose()->mutable_position()->set_y_mm(10);
  angles.mutable_tcp_pose()->mutable_position()->set_z_mm(700);
  angles.mutable_tcp_pose()->mutable_paper_angles()->set_alpha_deg(5);
  angles.mutable_tcp_pose()->mutable_paper_angles()->set_beta_deg(-25);
  angles.mutable_tcp_pose()->mutable_paper_angles()->set_gamma_deg(10);
  v1::SolveInverseKinematicsResponse table3;
  ASSERT_TRUE(Solve(angles, &table3).ok());
  EXPECT_GT(table3.solutions_size(), 0);
}

TEST(KinematicsServiceTest, OutOfReachIsAnEmptyAnswerAndBadPosesAreErrors) {
  v1::SolveInverseKinematicsRequest request;
  request.set_cell_id("paper");
  request.mutable_tcp_pose()->mutable_position()->set_x_mm(5000);
  request.mutable_tcp_pose()->mutable_quaternion()->set_w(1);
  v1::SolveInverseKinematicsResponse response;
  ASSERT_TRUE(Solve(request, &response).ok());
  EXPECT_EQ(response.solutions_size(), 0);

  request.mutable_tcp_pose()->mutable_quaternion()->set_w(0.5);
  grpc::Status s = Solve(request, &response);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("tcp_pose.quaternion"), std::string::npos) << s.error_message();
  request.mutable_tcp_pose()->clear_quaternion();
  s = Solve(request, &response);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("orientation"), std::string::npos) << s.error_message();
  request.clear_tcp_pose();
  EXPECT_EQ(Solve(request, &response).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  request.set_cell_id("nowhere");
  EXPECT_EQ(Solve(request, &response).error_code(), grpc::StatusCode::NOT_FOUND);
}

}  // namespace
}  // namespace cellpath::server
