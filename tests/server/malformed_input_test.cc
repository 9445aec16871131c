// Malformed requests get INVALID_ARGUMENT (or RESOURCE_EXHAUSTED / NOT_FOUND / UNIMPLEMENTED)
// with a message naming the file, line and field, and the server keeps serving: each bad
// request is followed by a good one.

#include <filesystem>

#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

using testing::CellToolpathRequest;
using testing::FileRequest;
using testing::Plan;
using testing::SharedServer;

struct Case {
  std::string name;
  v1::PlanToolpathRequest request;
  grpc::StatusCode code;
  std::string fragment;  // a part of the message
};

v1::PlanToolpathRequest Csv(const std::string& content, const std::string& name = "bad.csv") {
  return FileRequest("paper", name, content);
}

v1::PlanToolpathRequest Inline(void (*edit)(v1::InlineToolpath*)) {
  v1::PlanToolpathRequest request;
  request.set_cell_id("paper");
  v1::InlineToolpath* t = request.mutable_inline_toolpath();
  for (int i = 0; i < 3; ++i) {
    v1::ToolpathWaypoint* w = t->add_waypoints();
    w->mutable_pose()->mutable_position()->set_x_mm(550 + 10 * i);
    w->mutable_pose()->mutable_position()->set_y_mm(10);
    w->mutable_pose()->mutable_position()->set_z_mm(700);
    w->mutable_pose()->mutable_paper_angles()->set_beta_deg(-25);
  }
  request.mutable_options()->set_toolpath_frame(v1::TOOLPATH_FRAME_BASE);
  edit(t);
  return request;
}

const char kHeader[] = "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\n";

std::vector<Case> Cases() {
  std::vector<Case> cases;
  const std::string good_rows = "550,10,700,5,-25,10\n590,10,704,5,-45,10\n";
  cases.push_back({"bad number", Csv(std::string(kHeader) + good_rows + "590,abc,708,15,-45,15\n"),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.csv:4"});
  cases.push_back({"nan", Csv(std::string(kHeader) + good_rows + "590,nan,708,15,-45,15\n"),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.csv:4"});
  cases.push_back({"unknown directive", Csv("# speed: 3\n" + std::string(kHeader) + good_rows),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.csv:1"});
  cases.push_back({"unknown column",
                   Csv("x_mm,y_mm,z_mm,alpha_deg,beta_deg,omega_deg\n" + good_rows),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.csv:1"});
  cases.push_back({"truncated record", Csv(std::string(kHeader) + good_rows + "590,26,708,15\n"),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.csv:4"});
  cases.push_back({"truncated file", Csv(std::string(kHeader) + "550,10,700,5,-25,10\n590,1"),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.csv:3"});
  std::string garbage(4096, '\0');
  for (size_t i = 0; i < garbage.size(); ++i) garbage[i] = static_cast<char>((i * 7919) % 256);
  cases.push_back({"binary garbage", Csv(garbage), grpc::StatusCode::INVALID_ARGUMENT, "bad.csv"});
  cases.push_back({"empty", Csv(""), grpc::StatusCode::INVALID_ARGUMENT, "bad.csv"});
  cases.push_back({"one pose", Csv(std::string(kHeader) + "550,10,700,5,-25,10\n"),
                   grpc::StatusCode::INVALID_ARGUMENT, "at least two distinct poses"});
  cases.push_back({"unknown format", Csv(good_rows, "part.txt"), grpc::StatusCode::INVALID_ARGUMENT,
                   "toolpath_file.format is unset"});
  cases.push_back({"negative feed directive",
                   Csv("# feed_mm_per_s: -5\n" + std::string(kHeader) + good_rows),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.csv:1"});
  cases.push_back({"gcode garbage", FileRequest("paper", "bad.nc", "G1 X10 Y\x01\x02 Zqq\n"),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.nc"});
  cases.push_back({"apt garbage", FileRequest("paper", "bad.cls", "GOTO/1,2\nGOTO/abc\n"),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.cls"});

  cases.push_back({"no orientation", Inline([](v1::InlineToolpath* t) {
                     t->mutable_waypoints(1)->mutable_pose()->clear_paper_angles();
                   }),
                   grpc::StatusCode::INVALID_ARGUMENT, "inline_toolpath.waypoints[1].pose"});
  cases.push_back({"non-unit quaternion", Inline([](v1::InlineToolpath* t) {
                     t->mutable_waypoints(2)->mutable_pose()->mutable_quaternion()->set_w(2);
                   }),
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "inline_toolpath.waypoints[2].pose.quaternion must be a unit quaternion"});
  cases.push_back({"infinite position", Inline([](v1::InlineToolpath* t) {
                     t->mutable_waypoints(0)->mutable_pose()->mutable_position()->set_z_mm(
                         std::numeric_limits<double>::infinity());
                   }),
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "inline_toolpath.waypoints[0].pose.position must be finite"});
  cases.push_back({"negative feed", Inline([](v1::InlineToolpath* t) {
                     t->mutable_waypoints(1)->set_feed_mm_per_s(-5);
                   }),
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "inline_toolpath.waypoints[1].feed_mm_per_s must be > 0, got -5"});

  v1::PlanToolpathRequest tolerance = CellToolpathRequest("paper", "table3");
  tolerance.mutable_options()->set_tolerance_mm(-1);
  cases.push_back({"negative tolerance", tolerance, grpc::StatusCode::INVALID_ARGUMENT,
                   "options.tolerance_mm must be > 0, got -1"});
  v1::PlanToolpathRequest period = CellToolpathRequest("paper", "table3");
  period.mutable_options()->set_period_s(0);
  cases.push_back({"zero period", period, grpc::StatusCode::INVALID_ARGUMENT, "options.period_s"});
  v1::PlanToolpathRequest chunk = CellToolpathRequest("paper", "table3");
  chunk.mutable_options()->set_chunk_sample_count(5000);
  cases.push_back(
      {"huge chunks", chunk, grpc::StatusCode::INVALID_ARGUMENT, "options.chunk_sample_count"});
  v1::PlanToolpathRequest frame = CellToolpathRequest("paper", "table3");
  frame.mutable_options()->set_toolpath_frame(static_cast<v1::ToolpathFrame>(42));
  cases.push_back(
      {"unknown frame value", frame, grpc::StatusCode::INVALID_ARGUMENT, "options.toolpath_frame"});
  v1::PlanToolpathRequest none;
  none.set_cell_id("paper");
  cases.push_back({"no toolpath", none, grpc::StatusCode::INVALID_ARGUMENT, "toolpath is not set"});
  cases.push_back({"unknown cell toolpath", CellToolpathRequest("paper", "table9"),
                   grpc::StatusCode::NOT_FOUND, "table3"});
  for (const char* path : {"../violations/toolpaths/thin_plate.csv", "/etc/passwd",
                           "toolpaths/../../violations/cell.yaml"}) {
    v1::PlanToolpathRequest r;
    r.set_cell_id("paper");
    r.set_toolpath_path(path);
    cases.push_back(
        {std::string("path ") + path, r, grpc::StatusCode::INVALID_ARGUMENT, "toolpath_path"});
  }
  v1::PlanToolpathRequest missing;
  missing.set_cell_id("paper");
  missing.set_toolpath_path("toolpaths/none.csv");
  cases.push_back({"missing path", missing, grpc::StatusCode::NOT_FOUND, "toolpaths/none.csv"});
  cases.push_back({"100 MB content", Csv(std::string(100u << 20, '1')),
                   grpc::StatusCode::RESOURCE_EXHAUSTED, ""});

  // Issue 10: every number within its range, refused naming the line or the field.
  const std::string first = "550,10,700,5,-25,10\n";
  const std::string last = "590,26,708,15,-45,15\n";
  cases.push_back(
      {"y = 1e30 mm", Csv(std::string(kHeader) + first + "590,1e30,704,5,-45,10\n" + last),
       grpc::StatusCode::INVALID_ARGUMENT, "bad.csv:3: y_mm must be within ±100000 mm, got 1e+30"});
  cases.push_back({"x = 1e300 mm",
                   Csv(std::string(kHeader) + first + "1e300,10,704,5,-45,10\n" + last),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.csv:3: x_mm must be within"});
  cases.push_back({"fields of 1e154 and -1e308",
                   Csv(std::string(kHeader) + first +
                       "1e154,1e154,704,5,-45,10\n-1e308,26,-1e308,5,-45,10\n" + last),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.csv:3: x_mm must be within"});
  cases.push_back({"feed of 1e-300",
                   Csv("x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg,feed_mm_per_s\n"
                       "550,10,700,5,-25,10,\n590,10,704,5,-45,10,1e-300\n590,26,708,15,-45,15,\n"),
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "bad.csv:3: feed_mm_per_s must be within [0.001, 100000] mm/s, got 1e-300"});
  cases.push_back({"denormal tolerance",
                   Csv("# angular_tolerance_deg: 1e-310\n" + std::string(kHeader) + good_rows),
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "bad.csv:1: angular_tolerance_deg must not be a denormal number"});
  cases.push_back({"gcode X of 1e9 mm",
                   FileRequest("paper", "bad.nc", "G1 X1000000000 Y0 Z0 F600\n"),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.nc:1: X must be within ±100000 mm"});
  cases.push_back({"apt GOTO of 1e300", FileRequest("paper", "bad.cls", "GOTO/1e300,0,0\n"),
                   grpc::StatusCode::INVALID_ARGUMENT, "bad.cls:1: GOTO x must be within"});
  cases.push_back({"inline y of 1e30", Inline([](v1::InlineToolpath* t) {
                     t->mutable_waypoints(1)->mutable_pose()->mutable_position()->set_y_mm(1e30);
                   }),
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "inline_toolpath.waypoints[1].pose.position.y_mm must be within ±100000 mm, got "
                   "1e+30"});
  cases.push_back({"inline feed of 1e-300", Inline([](v1::InlineToolpath* t) {
                     t->mutable_waypoints(2)->set_feed_mm_per_s(1e-300);
                   }),
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "inline_toolpath.waypoints[2].feed_mm_per_s must be within"});
  cases.push_back({"inline angle of 1e20", Inline([](v1::InlineToolpath* t) {
                     t->mutable_waypoints(0)->mutable_pose()->mutable_paper_angles()->set_gamma_deg(
                         1e20);
                   }),
                   grpc::StatusCode::INVALID_ARGUMENT,
                   "inline_toolpath.waypoints[0].pose.paper_angles.gamma_deg must be within"});
  const std::pair<void (*)(v1::PlanOptions*), const char*> options[] = {
      {[](v1::PlanOptions* o) { o->set_feed_override_mm_per_s(1e-300); },
       "options.feed_override_mm_per_s must be within"},
      {[](v1::PlanOptions* o) { o->set_period_s(10); },
       "options.period_s must be within [0.0001, 1] s, got 10"},
      {[](v1::PlanOptions* o) { o->set_tolerance_mm(4.9e-324); },
       "options.tolerance_mm must not be a denormal number"},
      {[](v1::PlanOptions* o) { o->set_angular_tolerance_deg(1e300); },
       "options.angular_tolerance_deg must be within"},
      {[](v1::PlanOptions* o) { o->set_arc_tolerance_mm(1e-300); },
       "options.arc_tolerance_mm must be within"},
      {[](v1::PlanOptions* o) { o->set_rapid_feed_mm_per_s(1e300); },
       "options.rapid_feed_mm_per_s must be within"},
  };
  for (const auto& [edit, fragment] : options) {
    v1::PlanToolpathRequest request = CellToolpathRequest("paper", "table3");
    edit(request.mutable_options());
    cases.push_back({fragment, request, grpc::StatusCode::INVALID_ARGUMENT, fragment});
  }
  return cases;
}

TEST(MalformedInputTest, EachBadRequestFailsCleanlyAndTheServerKeepsServing) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    const testing::PlanResult r = Plan(SharedServer().trajectories(), c.request);
    EXPECT_EQ(r.status.error_code(), c.code) << r.status.error_message();
    EXPECT_NE(r.status.error_message().find(c.fragment), std::string::npos)
        << r.status.error_message();
    EXPECT_LE(r.status.error_message().size(), 1024u);
    EXPECT_EQ(r.headers, 0);
    const testing::PlanResult good =
        Plan(SharedServer().trajectories(), CellToolpathRequest("paper", "table1"));
    EXPECT_TRUE(good.status.ok()) << good.status.error_message();
  }
}

TEST(MalformedInputTest, ASymbolicLinkOutOfTheRootIsRefused) {
  testing::TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  std::filesystem::create_symlink(testing::kSourceCells + "/violations/toolpaths/thin_plate.csv",
                                  std::filesystem::path(root) / "paper/toolpaths/outside.csv");
  testing::TestServer server(root);
  v1::PlanToolpathRequest request;
  request.set_cell_id("paper");
  request.set_toolpath_path("toolpaths/outside.csv");
  const testing::PlanResult r = Plan(server.trajectories(), request);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(r.status.error_message().find("outside the cells root"), std::string::npos)
      << r.status.error_message();
  request.set_toolpath_path("toolpaths/table3.csv");
  EXPECT_TRUE(Plan(server.trajectories(), request).status.ok());
}

TEST(MalformedInputTest, LimitsAreResourceExhausted) {
  ServerLimits limits;
  limits.max_moves = 100;
  limits.max_planned_samples = 300;
  testing::TestServer server(testing::kSourceCells, limits);
  const testing::PlanResult moves =
      Plan(server.trajectories(), FileRequest("paper", "long.csv", testing::LongPoseCsv(500)));
  EXPECT_EQ(moves.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(moves.status.error_message().find("long.csv"), std::string::npos)
      << moves.status.error_message();
  const testing::PlanResult samples =
      Plan(server.trajectories(), CellToolpathRequest("paper", "table3"));  // 494 samples
  EXPECT_EQ(samples.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(Plan(server.trajectories(), CellToolpathRequest("paper", "table1")).status.ok());

  // The upload limit (samples a ValidateTrajectory sends, held by the server) does not limit
  // what a plan may have (streamed, not held).
  ServerLimits uploads;
  uploads.max_samples = 300;
  testing::TestServer upload_server(testing::kSourceCells, uploads);
  EXPECT_TRUE(
      Plan(upload_server.trajectories(), CellToolpathRequest("paper", "table3")).status.ok());
}

// Issue 10: an unreachable pose made `plan` exit 0, the summary's pass counting only the
// samples that hit it. A spike out of reach, run at the largest feed in the middle of a path
// sampled once a second, has no unreachable sample: the unvalidated verdict fails on the
// planner's notes, and the validated one on the events they make.
TEST(MalformedInputTest, AnUnreachablePoseAlwaysFailsThePlan) {
  const std::string csv =
      "# frame: base\n# feed_mm_per_s: 80\n"
      "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg,feed_mm_per_s\n"
      "550,10,700,5,-25,10,\n590,10,704,5,-25,10,\n590,26,708,5,-25,10,\n"
      "1500,26,708,5,-25,10,100000\n590,26,708,5,-25,10,100000\n"
      "560,26,708,5,-25,10,\n560,40,708,5,-25,10,\n";
  for (const bool validate : {false, true}) {
    SCOPED_TRACE(validate ? "validated" : "not validated");
    v1::PlanToolpathRequest request = FileRequest("paper", "spike.csv", csv);
    request.mutable_options()->set_period_s(1.0);
    request.mutable_options()->set_validate(validate);
    const testing::PlanResult r = Plan(SharedServer().trajectories(), request);
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    EXPECT_EQ(r.summary.trajectory().unreachable_sample_count(), 0);  // the scenario
    bool noted = false;
    for (const v1::PlanNote& note : r.summary.notes()) {
      noted = noted || note.kind() == v1::PLAN_NOTE_KIND_UNREACHABLE;
    }
    EXPECT_TRUE(noted);
    EXPECT_FALSE(r.summary.pass());
  }
  EXPECT_TRUE(
      Plan(SharedServer().trajectories(), CellToolpathRequest("paper", "table1")).status.ok());
}

}  // namespace
}  // namespace cellpath::server
