// PlanToolpath through the server equals the in-process pipeline of `cellpath validate`
// (client/job.cc + client/validate_command.cc): load, plan, sample, validate.

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/scene/collision_world.h"
#include "core/toolpath/pose_csv.h"
#include "core/toolpath/toolpath_reader.h"
#include "core/validate/validation.h"
#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

using testing::CellToolpathRequest;
using testing::FileRequest;
using testing::kSourceCells;
using testing::Plan;
using testing::PlanResult;
using testing::SharedServer;

constexpr double kDeg = 180.0 / std::numbers::pi;

// What `cellpath validate --cell DIR --toolpath FILE` computes, in process.
struct InProcess {
  std::unique_ptr<core::Cell> cell;
  std::unique_ptr<core::IkSolver> ik;
  core::MotionPlan plan;
  std::vector<core::JointSample> samples;
  core::ValidationReport report;
};

std::unique_ptr<InProcess> RunInProcess(const std::string& cell_dir, const std::string& file,
                                        std::optional<double> feed_mm_per_s = {}) {
  auto run = std::make_unique<InProcess>();
  absl::StatusOr<core::Cell> cell = core::LoadCell(cell_dir);
  EXPECT_TRUE(cell.ok()) << cell.status();
  run->cell = std::make_unique<core::Cell>(std::move(*cell));
  absl::StatusOr<core::Toolpath> toolpath = core::ReadPoseCsv(file);
  EXPECT_TRUE(toolpath.ok()) << toolpath.status();
  core::MotionOptions options = run->cell->motion;
  if (toolpath->feed) options.feed = *toolpath->feed;
  if (toolpath->tolerance) options.tolerance = *toolpath->tolerance;
  if (toolpath->angular_tolerance) options.angular_tolerance = *toolpath->angular_tolerance;
  if (toolpath->as_programmed) options.as_programmed = *toolpath->as_programmed;
  if (feed_mm_per_s) options.feed_override = *feed_mm_per_s * 1e-3;
  run->ik = core::MakeIkSolver(run->cell->robot);
  core::PlanContext context;
  context.robot = &run->cell->robot;
  context.ik = run->ik.get();
  context.X_FT = run->cell->tool.X_FT;
  if (toolpath->frame == "workpiece") {
    context.X_BP = run->cell->X_WB.inverse() * run->cell->workpiece.X_WP;
  }
  run->plan = *core::PlanToolpath(context, *toolpath, options);
  run->samples = *core::SampleTrajectory(run->plan, options.period);
  absl::StatusOr<core::SceneDescription> scene = core::BuildScene(*run->cell);
  EXPECT_TRUE(scene.ok()) << scene.status();
  absl::StatusOr<std::unique_ptr<core::CollisionWorld>> world =
      core::CollisionWorld::Create(run->cell->robot, *scene);
  EXPECT_TRUE(world.ok()) << world.status();
  const core::ValidationOptions validation = core::ToValidationOptions(run->cell->validation);
  run->report = *core::ValidateTrajectory(run->plan, &run->samples, world->get(), validation);
  return run;
}

// Same samples (count, joints to 1e-9 deg, moves, lines, flags) and same events.
void ExpectSameAsInProcess(const PlanResult& served, const InProcess& local) {
  ASSERT_TRUE(served.status.ok()) << served.status.error_message();
  EXPECT_TRUE(served.ordered);
  EXPECT_EQ(served.headers, 1);
  EXPECT_EQ(served.summaries, 1);
  // Exact as programmed or adapted; a lower bound with the feed schedule (the summary's is
  // the final count).
  if (served.header.duration_is_lower_bound()) {
    EXPECT_LE(served.header.sample_count(), static_cast<int64_t>(local.samples.size()));
  } else {
    EXPECT_EQ(served.header.sample_count(), static_cast<int64_t>(local.samples.size()));
  }
  EXPECT_EQ(served.summary.trajectory().sample_count(), static_cast<int64_t>(local.samples.size()));
  const v1::SampleChunk& chunk = served.samples;
  ASSERT_EQ(chunk.sample_count(), static_cast<int>(local.samples.size()));
  ASSERT_EQ(chunk.joint_positions_deg_size(), 6 * chunk.sample_count());
  ASSERT_EQ(chunk.status_flags_size(), chunk.sample_count());
  double worst = 0;
  for (int i = 0; i < chunk.sample_count(); ++i) {
    const core::JointSample& s = local.samples[static_cast<size_t>(i)];
    EXPECT_EQ(chunk.times_s(i), s.t);
    for (int j = 0; j < 6; ++j) {
      worst =
          std::max(worst, std::abs(chunk.joint_positions_deg(6 * i + j) - s.joints.q[j] * kDeg));
    }
    const core::PlanWaypoint& w = local.plan.waypoints[local.plan.moves[s.move].waypoint];
    EXPECT_EQ(chunk.moves(i), w.source_index);
    EXPECT_EQ(chunk.source_lines(i), w.source_line);
    EXPECT_EQ(chunk.corner_indices(i), s.blend);
    EXPECT_EQ(chunk.configurations(3 * i + 2), s.configuration.wrist);
    EXPECT_EQ(chunk.status_flags(i), s.flags) << "sample " << i;
  }
  EXPECT_LE(worst, 1e-9);
  ASSERT_EQ(served.events.size(), local.report.events.size());
  for (size_t i = 0; i < served.events.size(); ++i) {
    const core::Event& e = local.report.events[i];
    const v1::Event& r = served.events[i];
    EXPECT_EQ(r.kind(), static_cast<int>(e.kind) + 1);
    EXPECT_EQ(r.severity() == v1::SEVERITY_ERROR, e.severity == core::Severity::kError);
    EXPECT_EQ(r.move(), e.move);
    EXPECT_EQ(r.source_line(), e.source_line);
    EXPECT_EQ(r.body_a(), e.body_a);
    EXPECT_EQ(r.body_b(), e.body_b);
    EXPECT_EQ(r.message(), e.message);
    EXPECT_EQ(r.t_start_s(), e.t_start);
  }
  EXPECT_EQ(served.summary.pass(), local.report.summary.pass);
  EXPECT_EQ(served.summary.validation().pass(), local.report.summary.pass);
  EXPECT_EQ(served.summary.validation().error_count(), local.report.summary.errors);
  EXPECT_EQ(served.summary.event_count(), static_cast<int>(local.report.events.size()));
}

TEST(PlanToolpathTest, Table3EqualsTheInProcessPipeline) {
  const auto start = std::chrono::steady_clock::now();
  const PlanResult served =
      Plan(SharedServer().trajectories(), CellToolpathRequest("paper", "table3"));
  const double first_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const auto local =
      RunInProcess(kSourceCells + "/paper", kSourceCells + "/paper/toolpaths/table3.csv");
  ExpectSameAsInProcess(served, *local);
  EXPECT_TRUE(served.summary.pass());
  EXPECT_EQ(served.header.move_count(), 7);
  EXPECT_EQ(served.samples.waypoint_positions_size(), 8);
  EXPECT_EQ(served.header.toolpath_frame(), v1::TOOLPATH_FRAME_BASE);
  EXPECT_DOUBLE_EQ(served.header.feed_mm_per_s(), 80.0);
  EXPECT_EQ(served.summary.trajectory().corners_size(), 6);
  for (const v1::CornerSummary& c : served.summary.trajectory().corners()) {
    EXPECT_LE(c.deviation_mm(), c.tolerance_mm());
    EXPECT_DOUBLE_EQ(c.tolerance_mm(), 0.5);
  }
  EXPECT_NEAR(served.summary.trajectory().cycle_time_s(), local->plan.duration(), 1e-12);
  EXPECT_EQ(served.summary.trajectory().joint_peaks_size(), 6);
  // Nothing within the margin on Table 3: the served clearance is the in-process bound.
  ASSERT_TRUE(served.summary.validation().clearance().has_at_least_mm());
  EXPECT_NEAR(served.summary.validation().clearance().at_least_mm(),
              local->report.summary.clearance.at_least * 1e3, 1e-9);
  EXPECT_EQ(served.summary.validation().clearance().exact(), local->report.summary.clearance.exact);
  EXPECT_EQ(served.summary.validation().has_min_clearance_mm(),
            std::isfinite(local->report.summary.min_clearance));
  if (served.summary.validation().has_min_clearance_mm()) {
    EXPECT_NEAR(served.summary.validation().min_clearance_mm(),
                local->report.summary.min_clearance * 1e3, 1e-9);
  }

  // A second (cached) round trip, timed for the report.
  const auto again = std::chrono::steady_clock::now();
  const PlanResult cached =
      Plan(SharedServer().trajectories(), CellToolpathRequest("paper", "table3"));
  const double cached_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - again).count();
  ASSERT_TRUE(cached.status.ok());
  RecordProperty("first_round_trip_ms", std::to_string(first_ms));
  RecordProperty("cached_round_trip_ms", std::to_string(cached_ms));
  std::printf("Table 3 round trip: first %.1f ms (cell load included), cached %.1f ms\n", first_ms,
              cached_ms);
}

TEST(PlanToolpathTest, FileContentPathAndInlinePosesGiveTheSameTrajectory) {
  std::ifstream in(kSourceCells + "/paper/toolpaths/table3.csv");
  std::stringstream content;
  content << in.rdbuf();
  const PlanResult by_name =
      Plan(SharedServer().trajectories(), CellToolpathRequest("paper", "table3"));
  const PlanResult by_content =
      Plan(SharedServer().trajectories(), FileRequest("paper", "table3.csv", content.str()));
  v1::PlanToolpathRequest by_path_request;
  by_path_request.set_cell_id("paper");
  by_path_request.set_toolpath_path("toolpaths/table3.csv");
  const PlanResult by_path = Plan(SharedServer().trajectories(), by_path_request);

  // Table 3 as pose messages (the file's poses, feed and tolerance), in the base frame.
  v1::PlanToolpathRequest inline_request;
  inline_request.set_cell_id("paper");
  v1::InlineToolpath* poses = inline_request.mutable_inline_toolpath();
  poses->set_name("table3");
  poses->set_feed_mm_per_s(80);
  const double rows[8][6] = {{550, 10, 700, 5, -25, 10},  {590, 10, 704, 5, -45, 10},
                             {590, 26, 708, 15, -45, 15}, {582, 42, 708, 25, -40, 15},
                             {570, 30, 708, 20, -35, 15}, {558, 42, 704, 25, -30, 15},
                             {550, 26, 700, 15, -25, 15}, {550, 10, 700, 5, -25, 10}};
  for (int i = 0; i < 8; ++i) {
    v1::ToolpathWaypoint* w = poses->add_waypoints();
    w->mutable_pose()->mutable_position()->set_x_mm(rows[i][0]);
    w->mutable_pose()->mutable_position()->set_y_mm(rows[i][1]);
    w->mutable_pose()->mutable_position()->set_z_mm(rows[i][2]);
    w->mutable_pose()->mutable_paper_angles()->set_alpha_deg(rows[i][3]);
    w->mutable_pose()->mutable_paper_angles()->set_beta_deg(rows[i][4]);
    w->mutable_pose()->mutable_paper_angles()->set_gamma_deg(rows[i][5]);
    w->set_source_line(8 + i);
  }
  inline_request.mutable_options()->set_tolerance_mm(0.5);
  inline_request.mutable_options()->set_toolpath_frame(v1::TOOLPATH_FRAME_BASE);
  const PlanResult by_poses = Plan(SharedServer().trajectories(), inline_request);

  for (const PlanResult* r : {&by_name, &by_content, &by_path, &by_poses}) {
    ASSERT_TRUE(r->status.ok()) << r->status.error_message();
    ASSERT_EQ(r->samples.sample_count(), by_name.samples.sample_count());
    for (int i = 0; i < r->samples.sample_count(); i += 7) {
      for (int j = 0; j < 6; ++j) {
        EXPECT_NEAR(r->samples.joint_positions_deg(6 * i + j),
                    by_name.samples.joint_positions_deg(6 * i + j), 1e-9);
      }
      EXPECT_EQ(r->samples.source_lines(i), by_name.samples.source_lines(i));
    }
  }
  // Inline poses default to the workpiece frame: without the base frame they land elsewhere.
  inline_request.mutable_options()->clear_toolpath_frame();
  const PlanResult in_workpiece = Plan(SharedServer().trajectories(), inline_request);
  ASSERT_TRUE(in_workpiece.status.ok()) << in_workpiece.status.error_message();
  EXPECT_EQ(in_workpiece.header.toolpath_frame(), v1::TOOLPATH_FRAME_WORKPIECE);
}

TEST(PlanToolpathTest, ChunksAreBoundedAndOptionsApply) {
  v1::PlanToolpathRequest request = CellToolpathRequest("paper", "table3");
  request.mutable_options()->set_chunk_sample_count(64);
  request.mutable_options()->set_period_s(0.002);
  request.mutable_options()->set_tolerance_mm(0.25);
  request.mutable_options()->set_validate(false);
  const PlanResult r = Plan(SharedServer().trajectories(), request);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_TRUE(r.ordered);
  EXPECT_EQ(r.max_chunk, 64u);
  EXPECT_TRUE(r.header.duration_is_lower_bound());
  EXPECT_LE(r.header.sample_count(), r.samples.sample_count());
  EXPECT_EQ(r.summary.trajectory().sample_count(), r.samples.sample_count());
  EXPECT_DOUBLE_EQ(r.header.period_s(), 0.002);
  EXPECT_DOUBLE_EQ(r.header.tolerance_mm(), 0.25);
  EXPECT_FALSE(r.header.validate());
  EXPECT_FALSE(r.summary.has_validation());
  EXPECT_TRUE(r.events.empty());
  EXPECT_NEAR(r.samples.times_s(1), 0.002, 1e-15);
  for (const v1::CornerSummary& c : r.summary.trajectory().corners()) {
    EXPECT_LE(c.deviation_mm(), 0.25);
  }
  // The default: at most 1,000 samples per chunk.
  v1::PlanToolpathRequest fine = CellToolpathRequest("paper", "table3");
  fine.mutable_options()->set_period_s(0.0005);
  fine.mutable_options()->set_validate(false);
  const PlanResult f = Plan(SharedServer().trajectories(), fine);
  ASSERT_TRUE(f.status.ok());
  EXPECT_EQ(f.max_chunk, 1000u);
  EXPECT_GT(f.chunks, 3);
}

TEST(PlanToolpathTest, ViolationsAreEventsInAnOkStreamAsInProcess) {
  const std::string dir = kSourceCells + "/violations";
  for (const char* name : {"velocity_limit", "thin_plate", "unreachable", "configuration_change"}) {
    SCOPED_TRACE(name);
    const PlanResult served =
        Plan(SharedServer().trajectories(), CellToolpathRequest("violations", name));
    const auto local = RunInProcess(dir, dir + "/toolpaths/" + name + ".csv");
    ExpectSameAsInProcess(served, *local);
    EXPECT_FALSE(served.summary.pass());
    EXPECT_FALSE(served.events.empty());
  }
}

TEST(PlanToolpathTest, FeedOverrideAndAdaptationAsTheCommandLine) {
  v1::PlanToolpathRequest request = CellToolpathRequest("paper", "table3");
  request.mutable_options()->set_feed_override_mm_per_s(1000);
  const PlanResult fast = Plan(SharedServer().trajectories(), request);
  const auto local =
      RunInProcess(kSourceCells + "/paper", kSourceCells + "/paper/toolpaths/table3.csv", 1000.0);
  ExpectSameAsInProcess(fast, *local);
  request.mutable_options()->set_adapt_feed(true);
  const PlanResult adapted = Plan(SharedServer().trajectories(), request);
  ASSERT_TRUE(adapted.status.ok()) << adapted.status.error_message();
  EXPECT_TRUE(adapted.header.adapt_feed());
  EXPECT_GE(adapted.summary.plan_count(), 1);
  for (const v1::Event& e : adapted.events) {
    if (e.kind() == v1::EVENT_KIND_FEED_REDUCED) {
      EXPECT_EQ(e.unit(), "mm_per_s");
      EXPECT_LT(e.value(), 1000.0);
    }
  }
}

TEST(PlanToolpathTest, WorkpieceMovedIntoTheToolCollides) {
  v1::PlanToolpathRequest request = CellToolpathRequest("paper", "table3");
  v1::Pose* pose = request.mutable_options()->mutable_workpiece()->mutable_pose();
  pose->set_frame(v1::FRAME_WORLD);
  pose->mutable_position()->set_x_mm(577);
  pose->mutable_position()->set_y_mm(26);
  pose->mutable_position()->set_z_mm(775);
  pose->mutable_orientation()->set_w(1);
  const PlanResult r = Plan(SharedServer().trajectories(), request);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_FALSE(r.summary.pass());
  bool holder = false;
  for (const v1::Event& e : r.events) {
    holder = holder || (e.kind() == v1::EVENT_KIND_COLLISION &&
                        (e.body_a() == "tool/holder" || e.body_b() == "tool/holder"));
  }
  EXPECT_TRUE(holder);
}

TEST(PlanToolpathTest, TheClientsOwnWorkpieceMeshReplacesTheCells) {
  std::ifstream in(std::string(CELLPATH_SOURCE_DIR) + "/meshes/workpieces/paper_blank.stl",
                   std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  v1::PlanToolpathRequest request = CellToolpathRequest("paper", "table3");
  v1::Mesh* mesh = request.mutable_options()->mutable_workpiece()->mutable_mesh();
  mesh->set_content(bytes.str());
  mesh->set_file_name("blank.stl");
  mesh->set_length_unit(v1::LENGTH_UNIT_M);
  const PlanResult same = Plan(SharedServer().trajectories(), request);
  ASSERT_TRUE(same.status.ok()) << same.status.error_message();
  EXPECT_TRUE(same.summary.pass());
  // The same mesh read as millimetres is a thousandth of the size: still clear.
  mesh->set_length_unit(v1::LENGTH_UNIT_MM);
  const PlanResult tiny = Plan(SharedServer().trajectories(), request);
  ASSERT_TRUE(tiny.status.ok());
  // Garbage as a mesh is the request's error, naming the field.
  mesh->set_content("solid nothing\nthis is not an stl\n");
  const PlanResult bad = Plan(SharedServer().trajectories(), request);
  EXPECT_EQ(bad.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(bad.status.error_message().find("options.workpiece.mesh"), std::string::npos)
      << bad.status.error_message();
}

// G-code and APT CL data go through core::ParseToolpath: the server answers what the reader
// says (UNIMPLEMENTED while a reader is missing, OK or INVALID_ARGUMENT once it is there).
TEST(PlanToolpathTest, CamFormatsAreParsedByCore) {
  const std::string gcode =
      "G21 G90\nG1 X0 Y0 Z5 A0 B0 C0 F4800\nG1 X40 Y0 Z5\nG1 X40 Y20 Z5\nG1 X0 Y20 Z5\n";
  v1::PlanToolpathRequest request = FileRequest("paper", "square.nc", gcode);
  const PlanResult r = Plan(SharedServer().trajectories(), request);
  absl::StatusOr<core::Toolpath> local =
      core::ParseToolpath(gcode, core::ToolpathFormat::kGcode, "square.nc");
  if (!local.ok()) {
    EXPECT_EQ(static_cast<int>(r.status.error_code()), static_cast<int>(local.status().code()));
  } else {
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    EXPECT_EQ(r.header.toolpath_frame(), v1::TOOLPATH_FRAME_WORKPIECE);
    EXPECT_EQ(r.header.waypoint_count(), static_cast<int>(local->waypoints.size()));
  }
  const std::string apt = "GOTO/0,0,5,0,0,1\nGOTO/40,0,5,0,0,1\nGOTO/40,20,5,0,0,1\n";
  v1::PlanToolpathRequest cl = FileRequest("paper", "square.cls", apt);
  cl.mutable_toolpath_file()->set_format(v1::TOOLPATH_FORMAT_APT_CL);
  const PlanResult a = Plan(SharedServer().trajectories(), cl);
  absl::StatusOr<core::Toolpath> local_apt =
      core::ParseToolpath(apt, core::ToolpathFormat::kAptCl, "square.cls");
  if (!local_apt.ok()) {
    EXPECT_EQ(static_cast<int>(a.status.error_code()), static_cast<int>(local_apt.status().code()));
  } else {
    ASSERT_TRUE(a.status.ok()) << a.status.error_message();
  }
}

}  // namespace
}  // namespace cellpath::server
