// ListCells and GetCell, and the confinement of cell ids to the cells root.

#include <filesystem>
#include <numbers>

#include "core/cell/cell.h"
#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

using testing::kSourceCells;
using testing::SharedServer;
using testing::TempFolder;
using testing::TestServer;

constexpr double kDeg = 180.0 / std::numbers::pi;

grpc::Status GetCell(v1::CellService::Stub& stub, const std::string& id,
                     v1::GetCellResponse* response) {
  grpc::ClientContext context;
  v1::GetCellRequest request;
  request.set_cell_id(id);
  return stub.GetCell(&context, request, response);
}

TEST(CellServiceTest, ListsTheCellsOfTheRoot) {
  grpc::ClientContext context;
  v1::ListCellsResponse response;
  ASSERT_TRUE(SharedServer().cells().ListCells(&context, v1::ListCellsRequest(), &response).ok());
  std::vector<std::string> ids;
  for (const v1::CellSummary& c : response.cells()) {
    ids.push_back(c.cell_id());
    if (c.cell_id() == "paper") {
      EXPECT_EQ(c.name(), "paper");
      EXPECT_TRUE(c.load_error().empty()) << c.load_error();
      EXPECT_FALSE(c.robot_name().empty());
    }
  }
  EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end()));
  EXPECT_NE(std::find(ids.begin(), ids.end(), "paper"), ids.end());
  EXPECT_NE(std::find(ids.begin(), ids.end(), "violations"), ids.end());
  EXPECT_TRUE(response.next_page_token().empty());

  // One at a time.
  std::vector<std::string> paged;
  std::string token;
  for (int page = 0; page < 20; ++page) {
    grpc::ClientContext c;
    v1::ListCellsRequest request;
    request.set_page_size(1);
    request.set_page_token(token);
    v1::ListCellsResponse r;
    ASSERT_TRUE(SharedServer().cells().ListCells(&c, request, &r).ok());
    ASSERT_LE(r.cells_size(), 1);
    for (const v1::CellSummary& s : r.cells()) paged.push_back(s.cell_id());
    token = r.next_page_token();
    if (token.empty()) break;
  }
  EXPECT_EQ(paged, ids);
}

TEST(CellServiceTest, GetCellDescribesRobotFramesToolWorkpieceAndToolpaths) {
  v1::GetCellResponse response;
  ASSERT_TRUE(GetCell(SharedServer().cells(), "paper", &response).ok());
  const v1::Cell& cell = response.cell();
  absl::StatusOr<core::Cell> local = core::LoadCell(kSourceCells + "/paper");
  ASSERT_TRUE(local.ok());
  EXPECT_EQ(cell.cell_id(), "paper");
  ASSERT_EQ(cell.robot().joints_size(), 6);
  for (int j = 0; j < 6; ++j) {
    const core::JointLimits& l = local->robot.joints()[j].limits;
    const v1::JointLimits& r = cell.robot().joints(j).limits();
    EXPECT_EQ(cell.robot().joints(j).name(), local->robot.joints()[j].name);
    EXPECT_DOUBLE_EQ(r.lower_deg(), l.lower * kDeg);
    EXPECT_DOUBLE_EQ(r.upper_deg(), l.upper * kDeg);
    EXPECT_DOUBLE_EQ(r.velocity_deg_per_s(), l.velocity * kDeg);
    EXPECT_DOUBLE_EQ(r.acceleration_deg_per_s2(), l.acceleration * kDeg);
    EXPECT_DOUBLE_EQ(r.jerk_deg_per_s3(), l.jerk * kDeg);
  }
  EXPECT_NEAR(cell.robot().joints(0).limits().acceleration_deg_per_s2(), 3600, 1e-9);
  EXPECT_EQ(cell.robot().solver_kind(), v1::SOLVER_KIND_ANALYTIC);
  EXPECT_EQ(cell.robot().solver_reason(), "ortho-parallel arm with a spherical wrist");
  EXPECT_EQ(cell.robot().numeric_reason(), "");
  EXPECT_TRUE(cell.robot().configurations_defined());
  EXPECT_EQ(cell.base_pose().frame(), v1::FRAME_WORLD);
  EXPECT_EQ(cell.tool().tcp_pose().frame(), v1::FRAME_FLANGE);
  EXPECT_NEAR(cell.tool().tcp_pose().position().z_mm(), 200, 1e-9);
  EXPECT_EQ(cell.tool().parts_size(), 2);
  EXPECT_EQ(cell.workpiece().name(), "aluminium_blank");
  EXPECT_NEAR(cell.workpiece().pose().position().z_mm(), 695, 1e-9);
  EXPECT_GT(cell.workpiece().triangle_count(), 0);
  EXPECT_NEAR(cell.workpiece().bounds().max().z_mm(), 695, 1e-3);
  ASSERT_EQ(cell.fixtures_size(), 1);
  EXPECT_EQ(cell.fixtures(0).name(), "vise");
  EXPECT_EQ(cell.fixtures(0).shape(), v1::FIXTURE_SHAPE_MESH);
  EXPECT_DOUBLE_EQ(cell.validation().clearance_mm(), 5);
  EXPECT_DOUBLE_EQ(cell.motion().feed_mm_per_s(), 100);
  EXPECT_DOUBLE_EQ(cell.motion().period_s(), 0.004);
  bool table3 = false;
  for (const v1::CellToolpath& t : cell.toolpaths()) {
    if (t.name() == "table3") {
      table3 = true;
      EXPECT_EQ(t.path(), "toolpaths/table3.csv");
    }
  }
  EXPECT_TRUE(table3);
  EXPECT_FALSE(cell.body_names().empty());

  v1::GetCellResponse violations;
  ASSERT_TRUE(GetCell(SharedServer().cells(), "violations", &violations).ok());
  EXPECT_FALSE(violations.cell().environment().octomap_file_name().empty());
  EXPECT_GT(violations.cell().environment().occupied_leaf_count(), 0);
}

TEST(CellServiceTest, UnknownCellIsNotFound) {
  v1::GetCellResponse response;
  const grpc::Status s = GetCell(SharedServer().cells(), "no_such_cell", &response);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(s.error_message().find("no_such_cell"), std::string::npos) << s.error_message();
}

TEST(CellServiceTest, CellIdsAreConfinedToTheCellsRoot) {
  TempFolder folder;
  namespace fs = std::filesystem;
  const fs::path root = folder.path() / "cells";
  fs::create_directories(root / "not_a_cell");
  // A symbolic link out of the root to a real cell.
  fs::create_directory_symlink(fs::path(kSourceCells) / "paper", root / "escape");
  TestServer server(root.string());
  struct Case {
    std::string id;
    grpc::StatusCode code;
    std::string fragment;
  };
  const Case cases[] = {
      {"../paper", grpc::StatusCode::INVALID_ARGUMENT, "no '/', '..' or absolute path"},
      {"..", grpc::StatusCode::INVALID_ARGUMENT, "no '/', '..' or absolute path"},
      {"/etc", grpc::StatusCode::INVALID_ARGUMENT, "no '/', '..' or absolute path"},
      {kSourceCells + "/paper", grpc::StatusCode::INVALID_ARGUMENT, "absolute"},
      {"escape", grpc::StatusCode::INVALID_ARGUMENT, "outside the cells root"},
      {"not_a_cell", grpc::StatusCode::NOT_FOUND, "has no cell.yaml"},
      {"", grpc::StatusCode::INVALID_ARGUMENT, "cell_id is empty"},
      {"paper", grpc::StatusCode::NOT_FOUND, "not found"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.id);
    v1::GetCellResponse response;
    const grpc::Status s = GetCell(server.cells(), c.id, &response);
    EXPECT_EQ(s.error_code(), c.code) << s.error_message();
    EXPECT_NE(s.error_message().find(c.fragment), std::string::npos) << s.error_message();
    // The same rules for every RPC that names a cell.
    v1::PlanToolpathRequest plan;
    plan.set_cell_id(c.id);
    plan.set_cell_toolpath_name("table3");
    EXPECT_EQ(testing::Plan(server.trajectories(), plan).status.error_code(), c.code);
  }
  // The escape is not listed either.
  grpc::ClientContext context;
  v1::ListCellsResponse list;
  ASSERT_TRUE(server.cells().ListCells(&context, v1::ListCellsRequest(), &list).ok());
  EXPECT_EQ(list.cells_size(), 0);
}

}  // namespace
}  // namespace cellpath::server
