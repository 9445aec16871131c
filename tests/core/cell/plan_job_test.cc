// RunPlanJob, RunValidationJob, PreparedCell and SolveTcpPose: the pipeline of a request.

#include "core/cell/plan_job.h"
#include "core/cell/validation_job.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include "core/toolpath/gcode.h"
#include "core/toolpath/pose_csv.h"
#include "core/toolpath/toolpath_reader.h"

namespace cellpath::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::string kCells = std::string(CELLPATH_SOURCE_DIR) + "/cells";

const PreparedCell& Paper() {
  static const PreparedCell* cell = [] {
    absl::StatusOr<std::unique_ptr<const PreparedCell>> loaded =
        PreparedCell::Load(kCells + "/paper");
    EXPECT_TRUE(loaded.ok()) << loaded.status();
    return loaded.ok() ? loaded->release() : nullptr;
  }();
  return *cell;
}

Toolpath Table3() {
  absl::StatusOr<Toolpath> toolpath = ReadPoseCsv(kCells + "/paper/toolpaths/table3.csv");
  EXPECT_TRUE(toolpath.ok()) << toolpath.status();
  return *toolpath;
}

// A long zig-zag over the paper blank in the base frame, 1 mm moves.
Toolpath LongToolpath(int moves) {
  Toolpath toolpath;
  toolpath.source = "long.csv";
  for (int i = 0; i <= moves; ++i) {
    Waypoint w;
    const double x = 0.560 + 1e-3 * (i % 30), y = 0.015 + 0.5e-3 * ((i / 30) % 40);
    w.p = Vector3(x, y, 0.704);
    w.R = RotationFromPaperAngles(5 * kDeg, -30 * kDeg, 10 * kDeg);
    w.source_line = i + 1;
    toolpath.waypoints.push_back(w);
  }
  return toolpath;
}

// The events and the validation summary of a job equal a reference's, bit for bit.
void ExpectSameEvents(const std::vector<Event>& events, const std::vector<Event>& reference) {
  ASSERT_EQ(events.size(), reference.size());
  for (size_t k = 0; k < events.size(); ++k) {
    const Event &a = events[k], &b = reference[k];
    EXPECT_EQ(a.kind, b.kind) << k;
    EXPECT_EQ(a.t_start, b.t_start) << k;
    EXPECT_EQ(a.t_end, b.t_end) << k;
    EXPECT_EQ(a.value, b.value) << k;
    EXPECT_EQ(a.move, b.move) << k;
    EXPECT_EQ(a.source_line, b.source_line) << k;
    EXPECT_EQ(a.message, b.message) << k;
  }
}

void ExpectSameValidation(const ValidationSummary& v, const ValidationSummary& reference) {
  EXPECT_EQ(v.errors, reference.errors);
  EXPECT_EQ(v.warnings, reference.warnings);
  EXPECT_EQ(v.counts, reference.counts);
  EXPECT_EQ(v.max_deviation, reference.max_deviation);
  EXPECT_EQ(v.min_clearance, reference.min_clearance);
  EXPECT_EQ(v.jerk_ratio, reference.jerk_ratio);
  EXPECT_EQ(v.exact_collision_queries, reference.exact_collision_queries);
}

// Records what the job delivers.
class RecordingSink : public PlanJobSink {
 public:
  absl::Status OnPlanned(const PlanOutline& outline, const PlanJobSummary&) override {
    planned_count = outline.samples;
    planned_exact = outline.exact;
    moves = static_cast<size_t>(outline.moves);
    return absl::OkStatus();
  }
  absl::Status OnSamples(size_t first, std::span<const JointSample> chunk,
                         std::span<const Vector3> waypoint_positions,
                         std::span<const CornerSummary> chunk_corners) override {
    positions.insert(positions.end(), waypoint_positions.begin(), waypoint_positions.end());
    // Every point up to the last sample's target came (the points are the cleaned waypoints).
    EXPECT_GE(positions.size(), static_cast<size_t>(chunk.back().move) + 2);
    for (const CornerSummary& c : chunk_corners) corners.push_back(c);
    EXPECT_EQ(first, samples.size());
    max_chunk = std::max(max_chunk, chunk.size());
    samples.insert(samples.end(), chunk.begin(), chunk.end());
    ++chunks;
    return fail_after_chunks > 0 && chunks >= fail_after_chunks
               ? absl::CancelledError("the client went away")
               : absl::OkStatus();
  }
  absl::Status OnEvents(std::span<const Event> delivered) override {
    for (const Event& e : delivered) {
      // An event comes with the chunk that holds its start, or later.
      EXPECT_LE(e.t_start, samples.back().t + 1e-12);
      events.push_back(e);
    }
    return absl::OkStatus();
  }
  absl::Status OnSummary(const PlanJobSummary& s) override {
    summary = s;
    EXPECT_TRUE(summary.trajectory.corners.empty());
    EXPECT_EQ(summary.trajectory.corner_count, static_cast<int>(corners.size()));
    summary.trajectory.corners = corners;  // as a whole summary has them
    summarized = true;
    return absl::OkStatus();
  }

  bool planned_exact = true;
  size_t planned_count = 0, moves = 0, max_chunk = 0;
  std::vector<Vector3> positions;
  std::vector<CornerSummary> corners;
  int chunks = 0, fail_after_chunks = 0;
  std::vector<JointSample> samples;
  std::vector<Event> events;
  PlanJobSummary summary;
  bool summarized = false;
};

TEST(PlanJobTest, Table3EqualsPlanSampleValidate) {
  const Toolpath toolpath = Table3();
  PlanJobOptions options;
  options.chunk_samples = 100;
  RecordingSink sink;
  ASSERT_TRUE(RunPlanJob(Paper(), toolpath, options, Interrupt(), &sink).ok());
  ASSERT_TRUE(sink.summarized);

  // The command line's pipeline, by hand.
  MotionOptions motion = Paper().cell().motion;
  motion.feed = *toolpath.feed;
  motion.tolerance = *toolpath.tolerance;
  absl::StatusOr<MotionPlan> plan = PlanToolpath(Paper().context(), toolpath, motion);
  ASSERT_TRUE(plan.ok());
  std::vector<JointSample> samples = *SampleTrajectory(*plan, motion.period);
  absl::StatusOr<ValidationReport> report =
      ValidateTrajectory(*plan, &samples, &Paper().world(), Paper().validation_options());
  ASSERT_TRUE(report.ok());

  // The feed schedule's count is known at the end: the outline's is a lower bound.
  EXPECT_FALSE(sink.planned_exact);
  EXPECT_LE(sink.planned_count, samples.size());
  ASSERT_EQ(sink.samples.size(), samples.size());
  EXPECT_EQ(sink.max_chunk, 100u);
  for (size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(sink.samples[i].t, samples[i].t);
    EXPECT_EQ(sink.samples[i].joints.q, samples[i].joints.q);
    EXPECT_EQ(sink.samples[i].flags, samples[i].flags);
  }
  ASSERT_EQ(sink.events.size(), report->events.size());
  EXPECT_TRUE(sink.summary.validated);
  EXPECT_EQ(sink.summary.validation.pass, report->summary.pass);
  EXPECT_EQ(sink.summary.validation.min_clearance, report->summary.min_clearance);
  EXPECT_EQ(sink.summary.trajectory.corners.size(), 6u);
  EXPECT_EQ(sink.summary.frame, "base");
  EXPECT_EQ(sink.summary.options.feed, 0.08);
}

// A long program plans as it streams (IncrementalPlanner, several planning steps and
// validation blocks): every sample, event and summary figure equals the whole pipeline's
// (PlanToolpath, SampleTrajectory, ValidateTrajectory, Summarize), and so do the notes. The
// program has unreachable stretches (restarts, notes in several steps), repeated poses and
// a dip of the tool into the blank (collision events).
TEST(PlanJobTest, ALongProgramPlannedAsItStreamsEqualsTheWholePipeline) {
  Toolpath toolpath = LongToolpath(4000);
  for (int i = 0; i < static_cast<int>(toolpath.waypoints.size()); ++i) {
    Waypoint& w = toolpath.waypoints[static_cast<size_t>(i)];
    if (i % 1300 >= 600 && i % 1300 < 603) w.p = Vector3(3.0, 0, 0.7);  // out of reach
    if (i >= 2500 && i < 2540) w.p.z() -= 0.1;                          // the holder into the blank
    if (i % 911 == 3) toolpath.waypoints[static_cast<size_t>(i) + 1].p = w.p;  // nearly repeated
  }
  PlanJobOptions options;
  options.chunk_samples = 700;
  RecordingSink sink;
  ASSERT_TRUE(RunPlanJob(Paper(), toolpath, options, Interrupt(), &sink).ok());

  const MotionOptions& motion = sink.summary.options;
  absl::StatusOr<MotionPlan> plan = PlanToolpath(Paper().context(), toolpath, motion);
  ASSERT_TRUE(plan.ok()) << plan.status();
  ASSERT_GT(plan->waypoint_count, 3 * 1024);
  std::vector<JointSample> samples = *SampleTrajectory(*plan, motion.period);
  absl::StatusOr<ValidationReport> report =
      ValidateTrajectory(*plan, &samples, &Paper().world(), Paper().validation_options());
  ASSERT_TRUE(report.ok()) << report.status();
  const TrajectorySummary trajectory = Summarize(*plan, samples);

  EXPECT_EQ(sink.moves, static_cast<size_t>(plan->move_count()));
  ASSERT_EQ(sink.positions.size(), plan->waypoints.size());
  for (size_t i = 0; i < plan->waypoints.size(); ++i) {
    EXPECT_EQ(sink.positions[i], plan->waypoints[i].p);
  }
  EXPECT_EQ(sink.summary.trajectory.corners_within_tolerance, trajectory.corners_within_tolerance);
  ASSERT_EQ(sink.samples.size(), samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    const JointSample &a = sink.samples[i], &b = samples[i];
    ASSERT_EQ(a.t, b.t) << i;
    ASSERT_EQ(a.joints.q, b.joints.q) << i;
    ASSERT_EQ(a.joints.v, b.joints.v) << i;
    ASSERT_EQ(a.joints.a, b.joints.a) << i;
    ASSERT_EQ(a.p, b.p) << i;
    ASSERT_EQ(a.deviation, b.deviation) << i;
    ASSERT_EQ(a.move, b.move) << i;
    ASSERT_EQ(a.blend, b.blend) << i;
    ASSERT_EQ(a.source_index, b.source_index) << i;
    ASSERT_EQ(a.source_line, b.source_line) << i;
    ASSERT_EQ(a.flags, b.flags) << i;
  }
  ExpectSameEvents(sink.events, report->events);
  EXPECT_GT(report->summary.counts[static_cast<int>(EventKind::kCollision)], 0);
  EXPECT_GE(report->summary.counts[static_cast<int>(EventKind::kUnreachable)], 3);
  ExpectSameValidation(sink.summary.validation, report->summary);
  const TrajectorySummary& t = sink.summary.trajectory;
  EXPECT_EQ(t.cycle_time, trajectory.cycle_time);
  EXPECT_EQ(t.straight_deviation, trajectory.straight_deviation);
  EXPECT_EQ(t.peak_acceleration, trajectory.peak_acceleration);
  EXPECT_EQ(t.unreachable_samples, trajectory.unreachable_samples);
  ASSERT_EQ(t.corners.size(), trajectory.corners.size());
  for (size_t c = 0; c < t.corners.size(); ++c) {
    EXPECT_EQ(t.corners[c].waypoint, trajectory.corners[c].waypoint);
    EXPECT_EQ(t.corners[c].duration, trajectory.corners[c].duration);
    EXPECT_EQ(t.corners[c].deviation, trajectory.corners[c].deviation);
  }
  const std::vector<PlanNote> notes = InToolpathOrder(plan->notes);
  ASSERT_EQ(sink.summary.notes.size(), notes.size());
  for (size_t n = 0; n < notes.size(); ++n) {
    EXPECT_EQ(sink.summary.notes[n].message, notes[n].message);
  }
}

TEST(PlanJobTest, RequestOptionsOverrideTheFileAndTheCell) {
  PlanJobOptions options;
  options.period = 0.002;
  options.tolerance = 0.2e-3;
  options.validate = false;
  RecordingSink sink;
  ASSERT_TRUE(RunPlanJob(Paper(), Table3(), options, Interrupt(), &sink).ok());
  EXPECT_FALSE(sink.summary.validated);
  EXPECT_TRUE(sink.events.empty());
  EXPECT_EQ(sink.summary.options.period, 0.002);
  for (const CornerSummary& c : sink.summary.trajectory.corners) {
    EXPECT_EQ(c.tolerance, 0.2e-3);
    EXPECT_LE(c.deviation, 0.2e-3);
  }
  EXPECT_NEAR(sink.samples[1].t, 0.002, 1e-15);

  PlanJobOptions bad;
  bad.feed_override = -1;
  EXPECT_EQ(RunPlanJob(Paper(), Table3(), bad, Interrupt(), &sink).code(),
            absl::StatusCode::kInvalidArgument);
  PlanJobOptions frame;
  frame.frame = "tool";
  EXPECT_EQ(RunPlanJob(Paper(), Table3(), frame, Interrupt(), &sink).code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(PlanJobTest, LimitsAreResourceExhausted) {
  PlanJobOptions options;
  options.max_waypoints = 5;
  RecordingSink sink;
  absl::Status s = RunPlanJob(Paper(), Table3(), options, Interrupt(), &sink);
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(s.message().find("table3.csv"), std::string::npos) << s;
  options = PlanJobOptions();
  options.max_samples = 100;
  s = RunPlanJob(Paper(), Table3(), options, Interrupt(), &sink);
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted) << s;
}

TEST(PlanJobTest, ASinkErrorStopsTheJob) {
  PlanJobOptions options;
  options.chunk_samples = 10;
  RecordingSink sink;
  sink.fail_after_chunks = 2;
  EXPECT_EQ(RunPlanJob(Paper(), Table3(), options, Interrupt(), &sink).code(),
            absl::StatusCode::kCancelled);
  EXPECT_EQ(sink.chunks, 2);
  EXPECT_FALSE(sink.summarized);
}

// How late the work may stop in these tests [s]: within milliseconds on a quiet machine
// (bench/server_bench BM_DeadlineStop measures it through the server); CI shares two cores
// between parallel tests, so the tests allow more, far below the uncancelled job (> 10 s).
constexpr double kStopSlack = 1.0 * CELLPATH_SLOWDOWN;

TEST(PlanJobTest, ADeadlineStopsALongPlanWithinMilliseconds) {
  const Toolpath toolpath = LongToolpath(100'000);
  const PreparedCell& cell = Paper();  // loaded (meshes, BVHs) before the clock starts
  RecordingSink sink;
  const auto start = Interrupt::Clock::now();
  const Interrupt interrupt(start + std::chrono::milliseconds(50));
  const absl::Status s = RunPlanJob(cell, toolpath, PlanJobOptions(), interrupt, &sink);
  const double elapsed = std::chrono::duration<double>(Interrupt::Clock::now() - start).count();
  EXPECT_EQ(s.code(), absl::StatusCode::kDeadlineExceeded) << s;
  EXPECT_LT(elapsed, 0.050 + kStopSlack);
}

TEST(PlanJobTest, CancellationStopsALongPlanWithinMilliseconds) {
  const Toolpath toolpath = LongToolpath(100'000);
  const PreparedCell& cell = Paper();
  for (const bool adapt : {false, true}) {
    std::atomic<bool> cancelled{false};
    Interrupt::Clock::time_point set_at;
    std::thread canceller([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
      set_at = Interrupt::Clock::now();
      cancelled = true;
    });
    PlanJobOptions options;
    options.adapt_feed = adapt;
    RecordingSink sink;
    const absl::Status s = RunPlanJob(
        cell, toolpath, options, Interrupt(Interrupt::Clock::time_point::max(), &cancelled), &sink);
    const auto stopped = Interrupt::Clock::now();
    canceller.join();
    EXPECT_EQ(s.code(), absl::StatusCode::kCancelled) << s;
    EXPECT_LT(std::chrono::duration<double>(stopped - set_at).count(), kStopSlack);
  }
}

TEST(PlanJobTest, AWorkpieceMovedIntoTheToolIsACollision) {
  PlanJobOptions options;
  Isometry3 X_WP = Paper().cell().workpiece.X_WP;
  X_WP.translation().z() += 0.080;  // the blank's top 75 mm above the tip: holder inside it
  options.workpiece.X_WP = X_WP;
  RecordingSink sink;
  ASSERT_TRUE(RunPlanJob(Paper(), Table3(), options, Interrupt(), &sink).ok());
  EXPECT_FALSE(sink.summary.validation.pass);
  bool holder = false;
  for (const Event& e : sink.events) {
    if (e.kind == EventKind::kCollision && (e.body_a == "workpiece" || e.body_b == "workpiece")) {
      holder = holder || e.body_a == "tool/holder" || e.body_b == "tool/holder";
    }
  }
  EXPECT_TRUE(holder);
}

TEST(PlanJobTest, AWorkpieceMeshFromMemoryEqualsTheCellsMesh) {
  std::ifstream in(Paper().cell().workpiece.mesh, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  absl::StatusOr<TriangleMesh> mesh = LoadMeshFromMemory(bytes.str(), "blank.stl");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  PlanJobOptions options;
  options.workpiece.mesh = *mesh;
  RecordingSink with_mesh, without;
  ASSERT_TRUE(RunPlanJob(Paper(), Table3(), options, Interrupt(), &with_mesh).ok());
  ASSERT_TRUE(RunPlanJob(Paper(), Table3(), PlanJobOptions(), Interrupt(), &without).ok());
  EXPECT_EQ(with_mesh.summary.validation.min_clearance, without.summary.validation.min_clearance);
  EXPECT_EQ(with_mesh.events.size(), without.events.size());
}

TEST(PlanJobTest, ValidationJobOfPlannedSamplesPasses) {
  RecordingSink sink;
  ASSERT_TRUE(RunPlanJob(Paper(), Table3(), PlanJobOptions(), Interrupt(), &sink).ok());
  JointTrajectory trajectory;
  trajectory.has_velocities = trajectory.has_accelerations = true;
  for (const JointSample& s : sink.samples) {
    JointSample bare;
    bare.t = s.t;
    bare.joints = s.joints;
    trajectory.samples.push_back(bare);
  }
  absl::StatusOr<ValidationReport> r =
      RunValidationJob(Paper(), &trajectory, WorkpieceOverride(), 1'000'000, Interrupt());
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->summary.pass);
  // The planner's slow-down notes (feed_reduced) are not in the samples.
  size_t planned = 0;
  for (const Event& e : sink.events) planned += e.kind != EventKind::kFeedReduced;
  EXPECT_EQ(r->events.size(), planned);
  EXPECT_EQ(
      RunValidationJob(Paper(), &trajectory, WorkpieceOverride(), 10, Interrupt()).status().code(),
      absl::StatusCode::kResourceExhausted);
}

TEST(PreparedCellTest, AWorldWithTheSameWorkpieceChecksTheSamePairs) {
  WorkpieceOverride same;
  same.X_WP = Paper().cell().workpiece.X_WP;
  absl::StatusOr<std::unique_ptr<CollisionWorld>> world = Paper().WorldWithWorkpiece(same);
  ASSERT_TRUE(world.ok()) << world.status();
  auto names = [](const CollisionWorld& w) {
    std::vector<std::string> pairs;
    for (const auto& [a, b] : w.checked_pairs()) {
      pairs.push_back(w.bodies()[static_cast<size_t>(a)].name + "|" +
                      w.bodies()[static_cast<size_t>(b)].name);
    }
    std::sort(pairs.begin(), pairs.end());
    return pairs;
  };
  EXPECT_EQ(names(**world), names(Paper().world()));
  // A cell's workpiece pose without a mesh needs a cell with a workpiece: the paper cell has.
  WorkpieceOverride none;
  EXPECT_TRUE(Paper().WorldWithWorkpiece(none).ok());
}

// A world made with `reuse` shares the unchanged bodies' trees; it must check exactly what a
// world built from scratch checks: the same pairs and, at seeded random states, the same
// contacts and distances, with the workpiece moved and one of its vertices changed, and
// with a robot base pose that rules the reuse out.
TEST(PreparedCellTest, AWorldReusingTreesChecksWhatAFreshOneChecks) {
  absl::StatusOr<std::unique_ptr<const PreparedCell>> cell =
      PreparedCell::Load(kCells + "/violations");
  ASSERT_TRUE(cell.ok()) << cell.status();
  const RobotModel& robot = (*cell)->cell().robot;
  SceneDescription base = (*cell)->scene();
  base.always_colliding_samples = 0;  // as PreparedCell::WorldWithWorkpiece: the cell's pairs
  for (auto& pair : (*cell)->UncheckedPairs()) base.allowed_pairs.push_back(pair);
  std::vector<SceneDescription> scenes(2, base);
  for (BodyDescription& b : scenes[0].bodies) {
    if (b.kind != BodyKind::kWorkpiece) continue;
    b.X_FB.translation() += Vector3(0.01, -0.02, 0.005);
    b.mesh.vertices[0] += Vector3(0, 0, 1e-3);
  }
  scenes[1].X_WB.translation() += Vector3(0, 0, 0.1);
  std::mt19937 rng(7);
  for (const SceneDescription& scene : scenes) {
    absl::StatusOr<std::unique_ptr<CollisionWorld>> shared =
        CollisionWorld::Create(robot, scene, &(*cell)->world());
    absl::StatusOr<std::unique_ptr<CollisionWorld>> fresh = CollisionWorld::Create(robot, scene);
    ASSERT_TRUE(shared.ok()) << shared.status();
    ASSERT_TRUE(fresh.ok()) << fresh.status();
    EXPECT_EQ((*shared)->checked_pairs(), (*fresh)->checked_pairs());
    EXPECT_EQ((*shared)->memory_bytes(), (*fresh)->memory_bytes());
    CollisionChecker a(**shared), b(**fresh);
    std::vector<Contact> ca, cb;
    for (int k = 0; k < 100; ++k) {
      Joints q;
      for (int j = 0; j < kDof; ++j) {
        q[j] = std::uniform_real_distribution<double>(-1.5, 1.5)(rng);
      }
      a.CheckState(q, 0.05, &ca);
      b.CheckState(q, 0.05, &cb);
      ASSERT_EQ(ca.size(), cb.size()) << "state " << k;
      for (size_t c = 0; c < ca.size(); ++c) {
        EXPECT_EQ(ca[c].body_a, cb[c].body_a);
        EXPECT_EQ(ca[c].body_b, cb[c].body_b);
        EXPECT_EQ(ca[c].distance, cb[c].distance);
      }
    }
  }
}

TEST(PreparedCellTest, ListsTheFilesTheCellIsMadeOf) {
  const std::vector<std::string>& files = Paper().files();
  ASSERT_FALSE(files.empty());
  EXPECT_EQ(files.front(), kCells + "/paper/cell.yaml");
  auto has = [&](const std::string& suffix) {
    for (const std::string& f : files) {
      if (f.size() >= suffix.size() &&
          f.compare(f.size() - suffix.size(), suffix.size(), suffix) == 0) {
        return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(has("kr6_r900.urdf"));
  EXPECT_TRUE(has("paper_blank.stl"));
  EXPECT_TRUE(has("paper_vise.stl"));
  EXPECT_TRUE(has("spindle_holder.stl"));
  EXPECT_TRUE(has("table3.csv"));
}

TEST(SolveTcpPoseTest, EverySolutionReachesThePose) {
  Joints q;
  q << 0.2, -1.3, 1.5, 0.4, 0.7, -0.5;
  const Isometry3 X_BT = Paper().cell().robot.ForwardKinematics(q) * Paper().cell().tool.X_FT;
  absl::StatusOr<std::vector<TcpSolution>> solutions = SolveTcpPose(Paper(), X_BT, TcpFrame::kBase);
  ASSERT_TRUE(solutions.ok()) << solutions.status();
  ASSERT_GE(solutions->size(), 2u);
  bool found = false;
  for (const TcpSolution& s : *solutions) {
    const Isometry3 X =
        Paper().cell().robot.ForwardKinematics(s.solution.q) * Paper().cell().tool.X_FT;
    EXPECT_LT((X.translation() - X_BT.translation()).norm(), 1e-9);
    EXPECT_LT(RotationAngle(X.linear(), X_BT.linear()), 1e-9);
    EXPECT_TRUE(s.within_limits);
    found = found || (s.solution.q - q).norm() < 1e-9;
  }
  EXPECT_TRUE(found);
  // The same pose in the workpiece frame.
  const Isometry3 X_BP = *Paper().WorkpieceInBase(std::nullopt);
  absl::StatusOr<std::vector<TcpSolution>> in_workpiece =
      SolveTcpPose(Paper(), X_BP.inverse() * X_BT, TcpFrame::kWorkpiece);
  ASSERT_TRUE(in_workpiece.ok());
  EXPECT_EQ(in_workpiece->size(), solutions->size());
  // Out of reach: no solution, not an error.
  Isometry3 far = X_BT;
  far.translation().x() += 5.0;
  absl::StatusOr<std::vector<TcpSolution>> none = SolveTcpPose(Paper(), far, TcpFrame::kBase);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

namespace cellpath::core {
namespace {

TEST(PlanJobTest, WithoutValidationTheStreamedSamplesAndSummaryAreTheSame) {
  // The non-validating job samples chunk by chunk without keeping the trajectory; what it
  // delivers must equal the validating job's samples (the same plan, the same sampler).
  PlanJobOptions options;
  options.chunk_samples = 37;
  RecordingSink kept, streamed;
  ASSERT_TRUE(RunPlanJob(Paper(), Table3(), options, Interrupt(), &kept).ok());
  options.validate = false;
  ASSERT_TRUE(RunPlanJob(Paper(), Table3(), options, Interrupt(), &streamed).ok());
  ASSERT_EQ(streamed.samples.size(), kept.samples.size());
  EXPECT_EQ(streamed.planned_count, kept.planned_count);
  EXPECT_LE(streamed.max_chunk, 37u);
  for (size_t i = 0; i < kept.samples.size(); ++i) {
    EXPECT_EQ(streamed.samples[i].t, kept.samples[i].t);
    EXPECT_EQ(streamed.samples[i].joints.q, kept.samples[i].joints.q) << i;
    EXPECT_EQ(streamed.samples[i].joints.a, kept.samples[i].joints.a) << i;
  }
  const TrajectorySummary& a = kept.summary.trajectory;
  const TrajectorySummary& b = streamed.summary.trajectory;
  EXPECT_EQ(b.samples, a.samples);
  EXPECT_EQ(b.cycle_time, a.cycle_time);
  EXPECT_EQ(b.straight_deviation, a.straight_deviation);
  EXPECT_EQ(b.peak_velocity, a.peak_velocity);
  ASSERT_EQ(b.corners.size(), a.corners.size());
  for (size_t c = 0; c < a.corners.size(); ++c) {
    EXPECT_EQ(b.corners[c].deviation, a.corners[c].deviation);
  }
  EXPECT_TRUE(streamed.events.empty());
  EXPECT_TRUE(streamed.summarized);
}

}  // namespace
}  // namespace cellpath::core

namespace cellpath::core {
namespace {

TEST(PlanJobTest, UnreachableSamplesReportNoStraightDeviation) {
  // NX's variable-axis CL program on the paper cell: about a sixth of it is out of the KR6's
  // reach. Those samples hold no pose of the path (their deviation is that of a held joint
  // state, tens of mm), so the summary counts them as unreachable and reports the deviation
  // of the others.
  const std::string nx =
      std::string(CELLPATH_SHARED_DIR) + "/fixtures/toolpaths/nx_clsf/APT_Variable_Axis.txt";
  if (!std::filesystem::exists(nx)) GTEST_SKIP() << "shared fixtures absent";
  absl::StatusOr<Toolpath> toolpath = ReadToolpath(nx, ToolpathFormat::kAptCl);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  PlanJobOptions options;
  options.validate = false;
  RecordingSink sink;
  ASSERT_TRUE(RunPlanJob(Paper(), *toolpath, options, Interrupt(), &sink).ok());
  const TrajectorySummary& summary = sink.summary.trajectory;
  EXPECT_GT(summary.unreachable_samples, 0);
  // Exact on straight sections but for the chords joining dense stretches, which stay within
  // half the tolerance (the sample's deviation adds the chord's own, a bound).
  EXPECT_LT(summary.straight_deviation, 0.5 * sink.summary.options.tolerance + 1e-6);
  double held = 0;  // what the unreachable samples would have reported
  for (const JointSample& s : sink.samples) {
    if (s.flags & kSampleUnreachable) held = std::max(held, s.deviation);
  }
  EXPECT_GT(held, 1e-3);
}

}  // namespace
}  // namespace cellpath::core

// Validation runs block by block while the job streams; whatever the chunk size, a violating
// program gives the events, flags and summary of ValidateTrajectory on the whole vector, in
// order; events that cross a block boundary stay whole, and one block over the whole
// trajectory finds the same events and flags.
TEST(PlanJobTest, StreamedValidationEqualsWholeTrajectoryValidation) {
  absl::StatusOr<std::unique_ptr<const PreparedCell>> cell =
      PreparedCell::Load(kCells + "/violations");
  ASSERT_TRUE(cell.ok()) << cell.status();
  int crossing = 0;
  for (const CellToolpath& t : (*cell)->cell().toolpaths) {
    SCOPED_TRACE(t.name);
    absl::StatusOr<ToolpathFormat> format = ToolpathFormatFromPath(t.file);
    ASSERT_TRUE(format.ok());
    absl::StatusOr<Toolpath> toolpath = ReadToolpath(t.file, *format, {});
    ASSERT_TRUE(toolpath.ok()) << toolpath.status();

    // The reference: the whole trajectory in memory, validated by ValidateTrajectory.
    RecordingSink reference_sink;
    PlanJobOptions plain;
    plain.validate = false;
    ASSERT_TRUE(RunPlanJob(**cell, *toolpath, plain, Interrupt(), &reference_sink).ok());
    MotionOptions motion = reference_sink.summary.options;
    PlanContext context = (*cell)->context();
    if (reference_sink.summary.frame == "workpiece") {
      context.X_BP = *(*cell)->WorkpieceInBase(std::nullopt);
    }
    absl::StatusOr<MotionPlan> plan = PlanToolpath(context, *toolpath, motion);
    ASSERT_TRUE(plan.ok()) << plan.status();
    std::vector<JointSample> samples = *SampleTrajectory(*plan, motion.period);
    absl::StatusOr<ValidationReport> report =
        ValidateTrajectory(*plan, &samples, &(*cell)->world(), (*cell)->validation_options());
    ASSERT_TRUE(report.ok()) << report.status();
    for (size_t k = 1; k < report->events.size(); ++k) {
      EXPECT_LE(report->events[k - 1].t_start, report->events[k].t_start);
    }
    for (const Event& e : report->events) {
      for (size_t b = kValidationBlock; b < samples.size(); b += kValidationBlock) {
        if (e.t_start < samples[b].t && e.t_end >= samples[b].t) ++crossing;
      }
    }
    // The blocks change nothing but the collision sweep's bookkeeping (queries, the closest
    // pair's estimate above the margin): one block over everything finds the same events.
    {
      std::vector<JointSample> whole = *SampleTrajectory(*plan, motion.period);
      TrajectoryValidator validator(plan->context, &*plan, &(*cell)->world(),
                                    (*cell)->validation_options());
      ASSERT_TRUE(validator.Validate(whole, nullptr).ok());
      std::vector<Event> events;
      const ValidationSummary summary = validator.Finish(&events);
      ASSERT_EQ(events.size(), report->events.size());
      for (size_t k = 0; k < events.size(); ++k) {
        EXPECT_EQ(events[k].message, report->events[k].message);
        EXPECT_EQ(events[k].value, report->events[k].value);
      }
      for (size_t i = 0; i < samples.size(); ++i) {
        ASSERT_EQ(whole[i].flags, samples[i].flags) << "sample " << i;
      }
      EXPECT_EQ(summary.counts, report->summary.counts);
      EXPECT_EQ(summary.jerk_ratio, report->summary.jerk_ratio);
    }

    for (size_t chunk : {64, 5000}) {
      SCOPED_TRACE(chunk);
      PlanJobOptions options;
      options.chunk_samples = chunk;
      RecordingSink sink;
      ASSERT_TRUE(RunPlanJob(**cell, *toolpath, options, Interrupt(), &sink).ok());
      ASSERT_EQ(sink.samples.size(), samples.size());
      for (size_t i = 0; i < samples.size(); ++i) {
        ASSERT_EQ(sink.samples[i].flags, samples[i].flags) << "sample " << i;
      }
      ExpectSameEvents(sink.events, report->events);
      ExpectSameValidation(sink.summary.validation, report->summary);
    }
  }
  EXPECT_GT(crossing, 0) << "no event crosses a block boundary: the test proves little";
}

// Issue 12's acceptance, end to end: a program with O-word loops, a subroutine, parameters,
// a canned cycle, G93, G4, M6 and G64 P plans to exactly the moves of its hand expansion
// (tests/core/toolpath/gcode_interpreter_test.cc checks the reader's), with G64 P as the
// tolerance, the dwell as time at rest, the cycle's points as exact stops (no corner blended
// there, the tool at rest on each), the tool change as a note.
TEST(PlanJobTest, AGcodeProgramPlansToItsHandExpansionWithItsStops) {
  const std::string program =
      "%\n"
      "(cellpath: abc=angles)\n"
      "o<slot> sub\n"
      "G1 X[#1 + #2] F#<_feed>\n"
      "G1 Y#3\n"
      "o<slot> endsub\n"
      "G21 G90 G17 G64 P0.05\n"
      "T1 M6 (8MM END MILL)\n"
      "#<_feed> = 600\n"
      "G0 X0 Y0 Z5\n"
      "#10 = 0\n"
      "o100 while [#10 LT 2]\n"
      "o<slot> call [#10 * 10] [5] [#10 + 1]\n"
      "#10 = [#10 + 1]\n"
      "o100 endwhile\n"
      "G4 P0.5\n"
      "G98 G81 X30 Y0 Z-2 R1\n"
      "G80\n"
      "G93 G1 X40 A10 F6\n"
      "G94 F300\n"
      "o101 repeat [2]\n"
      "G91 G1 Z-1\n"
      "o101 endrepeat\n"
      "G90 M30\n"
      "%\n";
  absl::StatusOr<Toolpath> toolpath = ParseGcode(program, "part.ngc");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  PlanJobOptions options;
  options.validate = false;  // the cycle drills into the blank: the motion is what is tested
  RecordingSink sink;
  ASSERT_TRUE(RunPlanJob(Paper(), *toolpath, options, Interrupt(), &sink).ok());
  // The hand expansion in the workpiece frame [mm], placed on the blank's top face.
  const std::vector<Vector3> expansion = {{0, 0, 5},  {5, 0, 5},  {5, 1, 5},  {15, 1, 5},
                                          {15, 2, 5}, {30, 0, 5}, {30, 0, 1}, {30, 0, -2},
                                          {30, 0, 5}, {40, 0, 5}, {40, 0, 4}, {40, 0, 3}};
  const Isometry3 X_BP = *Paper().WorkpieceInBase(std::nullopt);
  ASSERT_EQ(sink.positions.size(), expansion.size());
  for (size_t i = 0; i < expansion.size(); ++i) {
    EXPECT_LT((sink.positions[i] - X_BP * (expansion[i] * 1e-3)).norm(), 1e-9) << "waypoint " << i;
  }
  EXPECT_NEAR(sink.summary.options.tolerance, 0.05e-3, 1e-15);  // G64 P0.05
  // No corner is blended at the dwell (waypoint 4) or the cycle's points (5-8).
  for (const CornerSummary& c : sink.summary.trajectory.corners) {
    EXPECT_TRUE(c.waypoint < 4 || c.waypoint > 8) << "corner at waypoint " << c.waypoint;
  }
  // The tool rests 0.5 s on the dwell's pose and passes each cycle point at rest.
  const auto at_rest = [&](const Vector3& p) {
    double first = -1, last = -1;
    for (const JointSample& s : sink.samples) {
      if ((s.p - p).norm() < 1e-6 && s.feed < 1e-3) {
        if (first < 0) first = s.t;
        last = s.t;
      }
    }
    return std::pair{first, last};
  };
  const auto [dwell_start, dwell_end] = at_rest(X_BP * (expansion[4] * 1e-3));
  EXPECT_GE(dwell_end - dwell_start, 0.5 - 2 * sink.summary.options.period);
  for (int k : {6, 7}) {
    double nearest = 1e9;
    for (const JointSample& s : sink.samples) {
      nearest = std::min(nearest, (s.p - X_BP * (expansion[k] * 1e-3)).norm());
    }
    EXPECT_LT(nearest, 1e-5) << "cycle point " << k;
  }
  // The dwell is in the programmed cycle time; the G93 move lasts its 1/6 min.
  EXPECT_GT(sink.summary.trajectory.programmed_cycle_time, 10.0 + 0.5);
  EXPECT_GE(sink.samples.back().t, sink.summary.trajectory.programmed_cycle_time);
  bool tool_note = false;
  for (const PlanNote& n : sink.summary.notes) {
    tool_note = tool_note || (n.kind == PlanNoteKind::kProgram &&
                              n.message.find("T1 (8MM END MILL)") != std::string::npos);
  }
  EXPECT_TRUE(tool_note);
  for (const PlanNote& n : sink.summary.notes) {
    EXPECT_NE(n.kind, PlanNoteKind::kUnreachable) << n.message;
  }
}

// A machine declaration that turns the tool upside down (A table about X at 180°, under tool
// centre point control) leaves most of the program out of reach: the reader warns that the
// tool points into the part, the job that most samples are unreachable with the declaration.
TEST(PlanJobTest, ADeclarationThatPutsTheProgramOutOfReachIsNamed) {
  const std::string program =
      "G21 G90 G43.4 H1\n"
      "G0 X0 Y0 Z5 A180\n"
      "G1 X10 F600\n"
      "G1 Y10\n"
      "G1 X0\n"
      "M30\n";
  ToolpathReadOptions read;
  read.machine = MachineKinematics{{{'A', RotaryAxisCarrier::kTable, Vector3::UnitX()}}};
  absl::StatusOr<Toolpath> toolpath = ParseGcode(program, "upside_down.ngc", read);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_TRUE(toolpath->machine_axes);
  PlanJobOptions options;
  options.validate = false;
  RecordingSink sink;
  ASSERT_TRUE(RunPlanJob(Paper(), *toolpath, options, Interrupt(), &sink).ok());
  bool into_part = false, out_of_reach = false;
  for (const PlanNote& n : sink.summary.notes) {
    if (n.kind != PlanNoteKind::kProgram) continue;
    into_part = into_part || n.message.find("pointing into the part") != std::string::npos;
    out_of_reach = out_of_reach || n.message.find("out of reach with the declared rotary axes") !=
                                       std::string::npos;
  }
  EXPECT_TRUE(into_part);
  EXPECT_TRUE(out_of_reach);
  // The same program without the turn is reachable and gets neither note.
  std::string upright = program;
  upright.replace(upright.find("A180"), 4, "A0");
  absl::StatusOr<Toolpath> plain = ParseGcode(upright, "upright.ngc", read);
  ASSERT_TRUE(plain.ok()) << plain.status();
  RecordingSink upright_sink;
  ASSERT_TRUE(RunPlanJob(Paper(), *plain, options, Interrupt(), &upright_sink).ok());
  for (const PlanNote& n : upright_sink.summary.notes) {
    EXPECT_NE(n.kind, PlanNoteKind::kUnreachable) << n.message;
    EXPECT_EQ(n.message.find("out of reach"), std::string::npos) << n.message;
  }
}

}  // namespace
}  // namespace cellpath::core
