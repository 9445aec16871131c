// The deburring cell (cells/deburring): a Stäubli TX2-60 — another geometry than the paper
// cell's KUKA KR 6 R900 (offset b = 20 mm between axes 1 and 4, candle zero pose, A4 and A6
// over a full turn, turned joint frames in the URDF) — on a riser turned about z, with an
// angled spindle whose TCP is pitched 30 deg against the flange, a pocketed housing and two
// box fixtures. Checks the kinematics against the data sheet, the analytic IK, the scene at
// the zero pose, and the expected results of the cell's toolpaths (README.md there).

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "absl/status/status.h"
#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/robot/ik_solver.h"
#include "core/scene/collision_world.h"
#include "core/toolpath/pose_csv.h"
#include "core/toolpath/toolpath_reader.h"
#include "core/validate/validation.h"

namespace cellpath::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::string kCellDir = std::string(CELLPATH_SOURCE_DIR) + "/cells/deburring";

// The cell, its IK solver and its collision world, loaded once.
struct LoadedCell {
  Cell cell;
  std::unique_ptr<IkSolver> ik;
  SceneDescription scene;
  std::unique_ptr<CollisionWorld> world;
  std::string error;
};

const LoadedCell& Deburring() {
  static const LoadedCell* loaded = [] {
    auto* l = new LoadedCell;
    absl::StatusOr<Cell> cell = LoadCell(kCellDir);
    if (!cell.ok()) {
      l->error = cell.status().ToString();
      return l;
    }
    l->cell = std::move(*cell);
    l->ik = MakeIkSolver(l->cell.robot);
    absl::StatusOr<SceneDescription> scene = BuildScene(l->cell);
    if (!scene.ok()) {
      l->error = scene.status().ToString();
      return l;
    }
    l->scene = std::move(*scene);
    absl::StatusOr<std::unique_ptr<CollisionWorld>> world =
        CollisionWorld::Create(l->cell.robot, l->scene);
    if (!world.ok()) {
      l->error = world.status().ToString();
      return l;
    }
    l->world = std::move(*world);
    return l;
  }();
  return *loaded;
}

double AngleBetween(const Matrix3& a, const Matrix3& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

std::string BodyName(const CollisionWorld& world, int index) { return world.bodies()[index].name; }

bool IsPair(const std::string& a, const std::string& b, const std::string& x,
            const std::string& y) {
  return (a == x && b == y) || (a == y && b == x);
}

// The toolpath as `cellpath validate` runs it (client/job.cc): cell defaults, the file's
// directives, the workpiece frame placed by the cell's workpiece.
struct PlannedRun {
  Toolpath toolpath;
  MotionOptions options;
  MotionPlan plan;
  std::vector<JointSample> samples;
  ValidationReport report;
};

void PlanAndValidate(const LoadedCell& l, Toolpath toolpath, PlannedRun* run) {
  run->toolpath = std::move(toolpath);
  ASSERT_EQ(run->toolpath.frame, "workpiece");
  MotionOptions& options = run->options;
  options = l.cell.motion;
  if (run->toolpath.feed) options.feed = *run->toolpath.feed;
  if (run->toolpath.tolerance) options.tolerance = *run->toolpath.tolerance;
  if (run->toolpath.angular_tolerance) options.angular_tolerance = *run->toolpath.angular_tolerance;
  PlanContext context;
  context.robot = &l.cell.robot;
  context.ik = l.ik.get();
  context.X_FT = l.cell.tool.X_FT;
  context.X_BP = l.cell.X_WB.inverse() * l.cell.workpiece.X_WP;
  absl::StatusOr<MotionPlan> plan = PlanToolpath(context, run->toolpath, options);
  ASSERT_TRUE(plan.ok()) << plan.status();
  run->plan = std::move(*plan);
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(run->plan, options.period);
  ASSERT_TRUE(samples.ok()) << samples.status();
  run->samples = std::move(*samples);
  const ValidationOptions validation = ToValidationOptions(l.cell.validation);
  absl::StatusOr<ValidationReport> report =
      ValidateTrajectory(run->plan, &run->samples, l.world.get(), validation);
  ASSERT_TRUE(report.ok()) << report.status();
  run->report = std::move(*report);
}

void PlanAndValidate(const LoadedCell& l, const std::string& file, PlannedRun* run) {
  absl::StatusOr<Toolpath> toolpath = ReadPoseCsv(kCellDir + "/toolpaths/" + file);
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  PlanAndValidate(l, std::move(*toolpath), run);
}

std::string Describe(const Event& e) {
  return std::string(EventKindName(e.kind)) +
         (e.severity == Severity::kError ? " error" : " warning") + " at move " +
         std::to_string(e.move) + " line " + std::to_string(e.source_line) + ": " + e.message;
}

// Distance from p to the segment a–b.
double DistanceToSegment(const Vector3& p, const Vector3& a, const Vector3& b) {
  const Vector3 d = b - a;
  const double length2 = d.squaredNorm();
  const double s = length2 > 0 ? std::clamp((p - a).dot(d) / length2, 0.0, 1.0) : 0.0;
  return (p - (a + s * d)).norm();
}

TEST(DeburringCellTest, LoadsTheCell) {
  const LoadedCell& l = Deburring();
  ASSERT_TRUE(l.error.empty()) << l.error;
  const Cell& cell = l.cell;
  EXPECT_EQ(cell.name, "deburring");
  EXPECT_EQ(cell.urdf, kCellDir + "/robot/tx2_60.urdf");
  const RobotModel& robot = cell.robot;
  EXPECT_EQ(robot.name(), "staubli_tx2_60");
  EXPECT_EQ(robot.base_link(), "base_link");
  EXPECT_EQ(robot.flange_link(), "tool0");
  // Ranges and nominal speeds of the Stäubli TX2-60 manual; accelerations from cell.yaml.
  const double lower_deg[kDof] = {-180, -127.5, -152.5, -270, -121, -270};
  const double upper_deg[kDof] = {180, 127.5, 152.5, 270, 132.5, 270};
  const double velocity_deg[kDof] = {435, 385, 500, 995, 1065, 1445};
  const double acceleration_deg[kDof] = {4350, 3850, 5000, 9950, 10650, 14450};
  for (int i = 0; i < kDof; ++i) {
    SCOPED_TRACE(i);
    const ChainJoint& joint = robot.joints()[i];
    EXPECT_EQ(joint.name, "joint_" + std::to_string(i + 1));
    EXPECT_NEAR(joint.limits.lower / kDeg, lower_deg[i], 1e-9);
    EXPECT_NEAR(joint.limits.upper / kDeg, upper_deg[i], 1e-9);
    EXPECT_NEAR(joint.limits.velocity / kDeg, velocity_deg[i], 1e-9);
    EXPECT_NEAR(joint.limits.acceleration / kDeg, acceleration_deg[i], 1e-9);
    EXPECT_NEAR(joint.limits.jerk / joint.limits.acceleration, 50.0, 1e-9);  // 0.02 s ramps
  }
  // On the 400 mm riser, turned 30 deg about z.
  EXPECT_TRUE(cell.X_WB.translation().isApprox(Vector3(0, 0, 0.4), 1e-15));
  EXPECT_LT(AngleBetween(cell.X_WB.linear(),
                         Eigen::AngleAxisd(30 * kDeg, Vector3::UnitZ()).toRotationMatrix()),
            1e-12);
  // The TCP: cutter tip at (45, 0, 190) mm on the flange, tool axis −Ry(30°)·z.
  EXPECT_EQ(cell.tool.name, "angled_deburring_spindle");
  EXPECT_TRUE(cell.tool.X_FT.translation().isApprox(Vector3(0.045, 0, 0.190), 1e-15));
  const Vector3 tool_axis = cell.tool.X_FT.linear().col(2);
  EXPECT_TRUE(tool_axis.isApprox(Vector3(-0.5, 0, -std::sqrt(3.0) / 2), 1e-12)) << tool_axis;
  ASSERT_EQ(cell.tool.parts.size(), 2u);
  EXPECT_EQ(cell.tool.parts[0].role, ToolPartRole::kHolder);
  EXPECT_EQ(cell.tool.parts[1].role, ToolPartRole::kCutter);
  EXPECT_EQ(cell.workpiece.name, "pocket_housing");
  EXPECT_TRUE(cell.workpiece.X_WP.translation().isApprox(Vector3(0.38, -0.04, 0.58), 1e-15));
  ASSERT_EQ(cell.fixtures.size(), 2u);
  EXPECT_EQ(cell.fixtures[0].shape, FixtureShape::kBox);
  EXPECT_TRUE(cell.fixtures[0].size.isApprox(Vector3(0.26, 0.26, 0.4), 1e-15));
  ASSERT_EQ(cell.allowed_collisions.size(), 1u);
  EXPECT_EQ(cell.allowed_collisions[0].body_a, "base_link");
  EXPECT_EQ(cell.allowed_collisions[0].body_b, "fixture/riser");
  ASSERT_EQ(cell.toolpaths.size(), 4u);
  for (const CellToolpath& t : cell.toolpaths) {
    EXPECT_TRUE(std::filesystem::exists(t.file)) << t.file;
  }
}

TEST(DeburringCellTest, InverseKinematicsIsAnalytic) {
  const LoadedCell& l = Deburring();
  ASSERT_TRUE(l.error.empty()) << l.error;
  EXPECT_TRUE(l.ik->analytic()) << l.ik->reason();
  EXPECT_EQ(l.ik->family(), IkFamily::kOpw);
}

// Flange poses computed by hand from the data sheet: axis 2 at 375 mm, upper arm 290 mm,
// offset b 20 mm along +y, forearm 310 mm, wrist centre to flange 70 mm; positive senses:
// A1 about +z, A2/A3/A5 about +y, A4/A6 along the arm.
TEST(DeburringCellTest, ForwardKinematicsMatchesTheDataSheet) {
  const LoadedCell& l = Deburring();
  ASSERT_TRUE(l.error.empty()) << l.error;
  const RobotModel& robot = l.cell.robot;
  struct Case {
    const char* what;
    Joints q_deg;
    Vector3 p_mm;
    Vector3 z_flange;
  };
  const Case cases[] = {
      // The candle: flange face up, 375 + 290 + 310 + 70 mm high, 20 mm to the side.
      {"zero", Joints::Zero(), Vector3(0, 20, 1045), Vector3::UnitZ()},
      // A2 = 90 deg tilts the stretched arm forward: the reach of 670 mm at axis 2 height.
      {"A2 90", (Joints() << 0, 90, 0, 0, 0, 0).finished(), Vector3(670, 20, 375),
       Vector3::UnitX()},
      // A3 = 90 deg bends the forearm forward at the elbow (665 mm high).
      {"A3 90", (Joints() << 0, 0, 90, 0, 0, 0).finished(), Vector3(380, 20, 665),
       Vector3::UnitX()},
      // A5 = 90 deg tilts the flange forward about the wrist centre (975 mm high).
      {"A5 90", (Joints() << 0, 0, 0, 0, 90, 0).finished(), Vector3(70, 20, 975), Vector3::UnitX()},
      // A4 = 90 deg first turns axis 5 to −x: A5 then tilts the flange toward +y.
      {"A4 90 A5 90", (Joints() << 0, 0, 0, 90, 90, 0).finished(), Vector3(0, 90, 975),
       Vector3::UnitY()},
      // A1 = 90 deg turns the whole arm, the offset b with it (+y → −x).
      {"A1 90", (Joints() << 90, 0, 0, 0, 0, 0).finished(), Vector3(-20, 0, 1045),
       Vector3::UnitZ()},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const Isometry3 X_BF = robot.ForwardKinematics(c.q_deg * kDeg);
    EXPECT_LT((X_BF.translation() * 1e3 - c.p_mm).norm(), 1e-9) << X_BF.translation() * 1e3;
    EXPECT_LT((X_BF.linear().col(2) - c.z_flange).norm(), 1e-12) << X_BF.linear();
  }
  // At q = 0 tool0 is aligned with base_link (x forward), whatever the link frames are.
  EXPECT_LT(AngleBetween(robot.ForwardKinematics(Joints::Zero()).linear(), Matrix3::Identity()),
            1e-12);
  // A6 turns the flange about its normal: at A6 = 90 deg its x axis points along +y.
  const Isometry3 X_BF6 =
      robot.ForwardKinematics((Joints() << 0, 0, 0, 0, 0, 90).finished() * kDeg);
  EXPECT_LT((X_BF6.linear().col(0) - Vector3::UnitY()).norm(), 1e-12);
  // The joint axes at q = 0 in the base frame, with their points: axis 2 at 375 mm, axis 3
  // 290 mm above it and 20 mm aside, the wrist centre (joint_5's frame) 310 mm above that.
  std::array<Isometry3, kDof> X;
  robot.JointFrames(Joints::Zero(), &X);
  const Vector3 axes[kDof] = {Vector3::UnitZ(), Vector3::UnitY(), Vector3::UnitY(),
                              Vector3::UnitZ(), Vector3::UnitY(), Vector3::UnitZ()};
  for (int i = 0; i < kDof; ++i) {
    EXPECT_LT((X[i].linear() * robot.joints()[i].axis - axes[i]).norm(), 1e-12) << i;
  }
  EXPECT_LT((X[1].translation() - Vector3(0, 0, 0.375)).norm(), 1e-12);
  EXPECT_LT((X[2].translation() - Vector3(0, 0.020, 0.665)).norm(), 1e-12);
  EXPECT_LT((X[4].translation() - Vector3(0, 0.020, 0.975)).norm(), 1e-12);
}

// FK → IK → FK on 10,000 seeded random joint states within the limits: the original state is
// among the analytic solutions, every solution reaches the pose, and the path-following
// solver returns to the state from a nearby one. A4 and A6 span 540 deg: their 2π copies
// inside the limits are solutions too.
TEST(DeburringCellTest, ForwardThenInverseRecoversRandomJointStates) {
  const LoadedCell& l = Deburring();
  ASSERT_TRUE(l.error.empty()) << l.error;
  const RobotModel& robot = l.cell.robot;
  std::mt19937 rng(20260612);
  int with_copies = 0, other_configuration = 0;
  double worst_position = 0, worst_angle = 0;
  constexpr int kCount = 10000;
  for (int n = 0; n < kCount; ++n) {
    Joints q;
    for (int j = 0; j < kDof; ++j) {
      const JointLimits& limits = robot.joints()[j].limits;
      q[j] = std::uniform_real_distribution<double>(limits.lower, limits.upper)(rng);
    }
    const Isometry3 X_BF = robot.ForwardKinematics(q);
    IkSolutions solutions;
    l.ik->SolveAll(X_BF, &solutions);
    double nearest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < solutions.count; ++i) {
      const Joints& s = solutions.solutions[i].q;
      const Isometry3 X = robot.ForwardKinematics(s);
      worst_position = std::max(worst_position, (X.translation() - X_BF.translation()).norm());
      worst_angle = std::max(worst_angle, AngleBetween(X.linear(), X_BF.linear()));
      EXPECT_TRUE(robot.WithinLimits(s, 1e-9)) << s.transpose();
      nearest = std::min(nearest, (s - q).cwiseAbs().maxCoeff());
    }
    with_copies += solutions.count > 8 ? 1 : 0;
    ASSERT_LT(nearest, 1e-7) << "sample " << n << ": q = " << q.transpose() / kDeg
                             << " deg not among " << solutions.count << " solutions";
    // Path following: from q itself, and from a nearby state of the same configuration (near
    // a singularity a nearby state may have another one, whose branch the solver prefers).
    IkSolution same;
    ASSERT_TRUE(l.ik->SolveNearest(X_BF, q, &same)) << n;
    ASSERT_LT((same.q - q).cwiseAbs().maxCoeff(), 1e-7) << n;
    Joints q_near = q;
    for (int j = 0; j < kDof; ++j) q_near[j] += 0.01 * (j % 2 == 0 ? 1 : -1);
    if (!(l.ik->ConfigurationOf(q_near) == l.ik->ConfigurationOf(q))) {
      ++other_configuration;
      continue;
    }
    IkSolution near;
    ASSERT_TRUE(l.ik->SolveNearest(X_BF, q_near, &near)) << n;
    ASSERT_LT((near.q - q).cwiseAbs().maxCoeff(), 1e-7) << n;
  }
  EXPECT_LT(worst_position, 1e-9);
  EXPECT_LT(worst_angle, 1e-9);
  // Most poses have 2π copies of A4 or A6 besides the up to 8 branches.
  EXPECT_GT(with_copies, kCount / 2);
  EXPECT_LT(other_configuration, kCount / 100);
}

TEST(DeburringCellTest, ZeroPoseIsFreeOfCollisions) {
  const LoadedCell& l = Deburring();
  ASSERT_TRUE(l.error.empty()) << l.error;
  const CollisionWorld& world = *l.world;
  // base_link, link_1 … link_6 (tool0 has no geometry), holder, cutter, housing, 2 fixtures.
  EXPECT_EQ(world.bodies().size(), 12u);
  // The generated meshes leave room between non-adjacent links: no pair is dropped as always
  // colliding.
  EXPECT_TRUE(world.always_colliding_pairs().empty());
  // The link meshes sit where the data sheet puts the links at q = 0, although the URDF's
  // link frames are turned (scripts/gen-meshes maps each link into its frame): bounding
  // boxes in the base frame [m] (link_2's flush side faces bulge by the smooth union's
  // k/4 = 5 mm).
  struct Box {
    const char* link;
    Vector3 lo, hi;
  };
  const Box boxes[] = {
      {"base_link", {-0.140, -0.100, 0.000}, {0.100, 0.100, 0.200}},
      {"link_2", {-0.076, -0.130, 0.299}, {0.076, -0.050, 0.729}},  // upper arm beside axis 1
      {"link_4", {-0.046, -0.038, 0.754}, {0.046, 0.078, 1.007}},   // forearm on axis 4
      {"link_6", {-0.025, -0.005, 1.025}, {0.025, 0.045, 1.045}},   // flange under tool0
  };
  std::array<Isometry3, kDof> X_B;
  l.cell.robot.JointFrames(Joints::Zero(), &X_B);
  for (const Box& expected : boxes) {
    SCOPED_TRACE(expected.link);
    const auto body =
        std::find_if(l.scene.bodies.begin(), l.scene.bodies.end(),
                     [&](const BodyDescription& b) { return b.name == expected.link; });
    ASSERT_NE(body, l.scene.bodies.end());
    const Isometry3 X_BL =
        (body->frame == kBaseFrame ? Isometry3::Identity() : X_B[body->frame]) * body->X_FB;
    Vector3 lo = Vector3::Constant(std::numeric_limits<double>::infinity()),
            hi = Vector3::Constant(-std::numeric_limits<double>::infinity());
    for (const Vector3& v : body->mesh.vertices) {
      lo = lo.cwiseMin(X_BL * v);
      hi = hi.cwiseMax(X_BL * v);
    }
    EXPECT_LT((lo - expected.lo).cwiseAbs().maxCoeff(), 0.002) << lo.transpose();
    EXPECT_LT((hi - expected.hi).cwiseAbs().maxCoeff(), 0.002) << hi.transpose();
  }
  CollisionChecker checker(world);
  std::vector<Contact> contacts;
  checker.CheckState(Joints::Zero(), l.cell.validation.clearance, &contacts);
  for (const Contact& c : contacts) {
    ADD_FAILURE() << BodyName(world, c.body_a) << " - " << BodyName(world, c.body_b) << " at "
                  << c.distance * 1e3 << " mm";
  }
  // The robot's foot stands on the riser: only the allowed pair keeps that from being
  // reported (as a clearance below the margin) at every sample.
  const int base = world.FindBody("base_link"), riser = world.FindBody("fixture/riser");
  ASSERT_GE(base, 0);
  ASSERT_GE(riser, 0);
  for (const auto& [a, b] : world.checked_pairs()) {
    EXPECT_FALSE((a == base && b == riser) || (a == riser && b == base));
  }
  SceneDescription unallowed = l.scene;
  unallowed.allowed_pairs.clear();
  absl::StatusOr<std::unique_ptr<CollisionWorld>> strict =
      CollisionWorld::Create(l.cell.robot, unallowed);
  ASSERT_TRUE(strict.ok()) << strict.status();
  CollisionChecker strict_checker(**strict);
  strict_checker.CheckState(Joints::Zero(), l.cell.validation.clearance, &contacts);
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_TRUE(IsPair(BodyName(**strict, contacts[0].body_a), BodyName(**strict, contacts[0].body_b),
                     "base_link", "fixture/riser"));
  EXPECT_LT(contacts[0].distance, 1e-4);  // flush: the foot plate on the riser's top face
  // The check is not vacuous: some random states within the limits make the arm or the tool
  // touch the robot, the riser or the table.
  std::mt19937 rng(7);
  int colliding = 0;
  for (int n = 0; n < 300; ++n) {
    Joints q;
    for (int j = 0; j < kDof; ++j) {
      const JointLimits& limits = l.cell.robot.joints()[j].limits;
      q[j] = std::uniform_real_distribution<double>(limits.lower, limits.upper)(rng);
    }
    checker.CheckState(q, 0.0, &contacts);
    colliding += contacts.empty() ? 0 : 1;
  }
  EXPECT_GT(colliding, 0);
  EXPECT_LT(colliding, 300);
  RecordProperty("colliding_random_states", colliding);
}

// The 5-axis rim chamfer validates without any event; every corner keeps its tolerance,
// measured here from the sampled FK tip against the commanded polyline.
TEST(DeburringCellTest, RimChamferValidatesCleanWithinTolerance) {
  const LoadedCell& l = Deburring();
  ASSERT_TRUE(l.error.empty()) << l.error;
  PlannedRun run;
  ASSERT_NO_FATAL_FAILURE(PlanAndValidate(l, "rim_chamfer.csv", &run));
  const MotionPlan& plan = run.plan;
  ASSERT_EQ(run.toolpath.waypoints.size(), 51u);
  ASSERT_EQ(plan.waypoints.size(), 51u);  // nothing dropped
  // The feed schedule slows a few corners where a wrist joint's jerk would bind (warnings that
  // say so, costing well under 1% of the cycle); nothing else is noted.
  double lost = 0;
  for (const PlanNote& note : plan.notes) {
    if (note.kind == PlanNoteKind::kFeedReduced) {
      lost += note.slowdown.time_lost;
      continue;
    }
    ADD_FAILURE() << note.message;
  }
  EXPECT_LT(lost, 0.01 * plan.duration());
  for (const Event& e : run.report.events) {
    if (e.kind != EventKind::kFeedReduced) ADD_FAILURE() << Describe(e);
  }
  EXPECT_TRUE(run.report.summary.pass);

  // Every interior waypoint is a corner (of the path or of the tool axis), each blended
  // within the tolerances.
  const double tolerance = run.options.tolerance;
  EXPECT_DOUBLE_EQ(tolerance, 0.2e-3);
  EXPECT_EQ(plan.blends.size(), plan.waypoints.size() - 2);
  for (const CornerBlend& b : plan.blends) {
    EXPECT_TRUE(b.within_tolerance) << "corner at waypoint " << b.waypoint;
    EXPECT_LE(b.deviation, tolerance) << b.waypoint;
    EXPECT_LE(b.angular_deviation, run.options.angular_tolerance) << b.waypoint;
  }
  double worst_blend = 0, worst_straight = 0;
  for (const JointSample& s : run.samples) {
    if (s.blend >= 0) {
      const int w = plan.blends[s.blend].waypoint;
      const double d =
          std::min(DistanceToSegment(s.p, plan.waypoints[w - 1].p, plan.waypoints[w].p),
                   DistanceToSegment(s.p, plan.waypoints[w].p, plan.waypoints[w + 1].p));
      worst_blend = std::max(worst_blend, d);
    } else {
      worst_straight = std::max(worst_straight, DistanceToSegment(s.p, plan.waypoints[s.move].p,
                                                                  plan.waypoints[s.move + 1].p));
    }
  }
  EXPECT_LE(worst_blend, tolerance + 1e-9);
  EXPECT_GT(worst_blend, 0.05 * tolerance) << "the corners must use their tolerance";
  EXPECT_LT(worst_straight, 1e-6);

  // The poses are in the workpiece frame: the first commanded tip is corner 0 of the rim,
  // 30 mm up the tool axis, placed by the housing's pose in the world.
  const Vector3 p_W = l.cell.X_WB * plan.waypoints[0].p;
  const Vector3 expected_W =
      l.cell.workpiece.X_WP *
      (1e-3 * (Vector3(-60, -35.354, -0.354) + 30 * Vector3(0, 1, 1).normalized()));
  EXPECT_LT((p_W - expected_W).norm(), 1e-5) << p_W.transpose();

  // The wrist stays clear of its singularity, and it does not wind up: after the second loop
  // the joints are back where the first loop ended (the poses differ by 0.5 mm of depth).
  double min_q5 = std::numeric_limits<double>::infinity();
  for (const JointSample& s : run.samples) min_q5 = std::min(min_q5, std::abs(s.joints.q[4]));
  EXPECT_GT(min_q5, 15 * kDeg);
  const Joints q_first = plan.waypoints[25].anchor.q, q_second = plan.waypoints[49].anchor.q;
  EXPECT_LT((q_first - q_second).cwiseAbs().maxCoeff(), 2 * kDeg)
      << q_first.transpose() / kDeg << " vs " << q_second.transpose() / kDeg;

  // The holder stays beyond the clearance margin from the housing (exact distances at the
  // samples). Closest are the corner pivots' ends: leaning along one side at a corner, the
  // collet nut (30 mm up the 45° tool axis, radius 11 mm) hangs over the next side's rim,
  // 21.2 − 7.8 + 0.35 ≈ 13.8 mm above it.
  CollisionChecker checker(*l.world);
  std::vector<Contact> contacts;
  double holder_to_housing = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < run.samples.size(); i += 4) {  // the pivots dwell: many samples
    checker.CheckState(run.samples[i].joints.q, 0.05, &contacts);
    for (const Contact& c : contacts) {
      if (IsPair(BodyName(*l.world, c.body_a), BodyName(*l.world, c.body_b), "tool/holder",
                 "workpiece")) {
        holder_to_housing = std::min(holder_to_housing, c.distance);
      }
    }
  }
  EXPECT_GT(holder_to_housing, l.cell.validation.clearance);
  EXPECT_NEAR(holder_to_housing, 0.0138, 0.001);
  RecordProperty("holder_to_housing_mm", std::to_string(holder_to_housing * 1e3));
}

// The plunge deeper than the cutter's stick-out: exactly one error, the holder entering the
// housing at move 4; the cutter cutting the floor is no event.
TEST(DeburringCellTest, HolderHitsFloorAtMoveFour) {
  const LoadedCell& l = Deburring();
  ASSERT_TRUE(l.error.empty()) << l.error;
  PlannedRun run;
  ASSERT_NO_FATAL_FAILURE(PlanAndValidate(l, "holder_hits_floor.csv", &run));
  const ValidationReport& r = run.report;
  std::string all;
  for (const Event& e : r.events) all += "  " + Describe(e) + "\n";
  EXPECT_FALSE(r.summary.pass);
  EXPECT_EQ(r.summary.errors, 1) << all;
  int hits = 0;
  for (const Event& e : r.events) {
    EXPECT_EQ(e.move, 4) << Describe(e);
    EXPECT_TRUE(e.body_a != "tool/cutter" && e.body_b != "tool/cutter") << Describe(e);
    if (e.severity != Severity::kError) {
      EXPECT_EQ(e.kind, EventKind::kClearance) << Describe(e);
      continue;
    }
    EXPECT_EQ(e.kind, EventKind::kCollision) << Describe(e);
    EXPECT_EQ(e.source_line, 14) << Describe(e);
    EXPECT_TRUE(IsPair(e.body_a, e.body_b, "tool/holder", "workpiece")) << Describe(e);
    ++hits;
  }
  EXPECT_EQ(hits, 1) << all;
  // Where move 4 starts (row 3), the collet nut is 15 mm above the pocket floor; at the end
  // of move 4 (row 4) it is 3 mm into it.
  ASSERT_EQ(run.plan.waypoints.size(), 5u);
  CollisionChecker checker(*l.world);
  std::vector<Contact> contacts;
  checker.CheckState(run.plan.waypoints[3].anchor.q, 0.03, &contacts);
  double holder_to_floor = std::numeric_limits<double>::infinity();
  for (const Contact& c : contacts) {
    if (IsPair(BodyName(*l.world, c.body_a), BodyName(*l.world, c.body_b), "tool/holder",
               "workpiece")) {
      holder_to_floor = std::min(holder_to_floor, c.distance);
    }
  }
  EXPECT_NEAR(holder_to_floor, 0.015, 0.0005);
  checker.CheckState(run.plan.waypoints[4].anchor.q, 0.0, &contacts);
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_TRUE(IsPair(BodyName(*l.world, contacts[0].body_a), BodyName(*l.world, contacts[0].body_b),
                     "tool/holder", "workpiece"));
}

// The G-code and APT versions of the rim chamfer carry the CSV's poses (G-code: A B C = α β
// γ, so the whole orientation; APT: the tool axis), then a 20 mm retract up. Skipped while
// the readers are not built.
TEST(DeburringCellTest, GcodeAndAptMatchThePoseCsv) {
  absl::StatusOr<Toolpath> csv = ReadPoseCsv(kCellDir + "/toolpaths/rim_chamfer.csv");
  ASSERT_TRUE(csv.ok()) << csv.status();
  int read = 0;
  for (const char* file : {"rim_chamfer.nc", "rim_chamfer.cls"}) {
    SCOPED_TRACE(file);
    const std::string path = kCellDir + "/toolpaths/" + file;
    absl::StatusOr<ToolpathFormat> format = ToolpathFormatFromPath(path);
    ASSERT_TRUE(format.ok()) << format.status();
    absl::StatusOr<Toolpath> other = ReadToolpath(path, *format);
    if (absl::IsUnimplemented(other.status())) continue;
    ASSERT_TRUE(other.ok()) << other.status();
    ++read;
    const bool gcode = *format == ToolpathFormat::kGcode;
    ASSERT_EQ(other->waypoints.size(), csv->waypoints.size() + 1);
    for (size_t i = 0; i < csv->waypoints.size(); ++i) {
      const Waypoint& a = csv->waypoints[i];
      const Waypoint& b = other->waypoints[i];
      EXPECT_LT((a.p - b.p).norm(), 1e-6) << i;  // the CSV has 3 decimals, the CLS 4
      EXPECT_LT((a.R.col(2) - b.R.col(2)).norm(), 1e-5) << i;
      if (gcode) {
        EXPECT_LT(AngleBetween(a.R, b.R), 1e-5) << i;
      }
    }
    const Vector3 retract = other->waypoints.back().p - csv->waypoints.back().p;
    EXPECT_LT((retract - Vector3(0, 0, 0.020)).norm(), 1e-6) << retract.transpose();
    // F2400 mm/min and FEDRAT/MMPM,2400 are the CSV's 40 mm/s.
    EXPECT_NEAR(other->waypoints[10].feed.value_or(other->feed.value_or(0)), 0.040, 1e-9);
  }
  if (read == 0) GTEST_SKIP() << "the G-code and APT readers are not built yet";
}

// The G-code version carries the whole orientation (A B C = α β γ) and validates as clean as
// the CSV, its closing rapid included. (The APT version does not: CL data has no spin about
// the tool axis, and the reader's transported spin does not suit the angled head on both
// loops; see the next test and README.md.)
TEST(DeburringCellTest, RimChamferGcodeValidatesClean) {
  const LoadedCell& l = Deburring();
  ASSERT_TRUE(l.error.empty()) << l.error;
  absl::StatusOr<Toolpath> gcode =
      ReadToolpath(kCellDir + "/toolpaths/rim_chamfer.nc", ToolpathFormat::kGcode);
  if (absl::IsUnimplemented(gcode.status())) GTEST_SKIP() << gcode.status();
  ASSERT_TRUE(gcode.ok()) << gcode.status();
  EXPECT_EQ(gcode->frame, "workpiece");  // G-code speaks work coordinates
  PlannedRun run;
  ASSERT_NO_FATAL_FAILURE(PlanAndValidate(l, std::move(*gcode), &run));
  EXPECT_EQ(run.plan.waypoints.size(), 52u);
  for (const Event& e : run.report.events) {
    if (e.kind != EventKind::kFeedReduced) ADD_FAILURE() << Describe(e);
  }
  EXPECT_TRUE(run.report.summary.pass);
  for (const CornerBlend& b : run.plan.blends) {
    EXPECT_LE(b.deviation, run.options.tolerance) << b.waypoint;
  }
}

// The APT version: CL data gives only the tool axis, and the reader carries the spin along
// the path (parallel transport, core/toolpath/apt_cl.h), so neighbouring poses differ by the
// turn of the axis alone and every pose is reachable. (With each spin taken from its axis
// alone, corner 3 and side 3 — moves 19–22 and 43–46 — had no IK solution within limits.)
// It does not validate clean yet (README.md): the transported spin comes back turned 102.5°
// after each loop (the solid angle of the axis's 45° cone), and the wrist flips on the second
// loop; the start spin gives joint_3 jerk and acceleration errors in the first corner.
TEST(DeburringCellTest, RimChamferAptSpinFollowsTheAxisAndEveryPoseIsReachable) {
  const LoadedCell& l = Deburring();
  ASSERT_TRUE(l.error.empty()) << l.error;
  absl::StatusOr<Toolpath> apt =
      ReadToolpath(kCellDir + "/toolpaths/rim_chamfer.cls", ToolpathFormat::kAptCl);
  if (absl::IsUnimplemented(apt.status())) GTEST_SKIP() << apt.status();
  ASSERT_TRUE(apt.ok()) << apt.status();
  ASSERT_EQ(apt->waypoints.size(), 52u);
  for (size_t i = 1; i < apt->waypoints.size(); ++i) {
    const Waypoint& a = apt->waypoints[i - 1];
    const Waypoint& b = apt->waypoints[i];
    EXPECT_NEAR(RotationAngle(a.R, b.R),
                core::AngleBetween(Vector3(a.R.col(2)), Vector3(b.R.col(2))), 1e-12)
        << i;
    EXPECT_FALSE(b.gamma.has_value());
  }
  // After the first loop (row 25, the first corner again) the spin has turned about the axis.
  const Waypoint& start = apt->waypoints[1];
  const Waypoint& looped = apt->waypoints[25];
  EXPECT_LT((start.R.col(2) - looped.R.col(2)).norm(), 1e-6);
  const double spin = RotationAngle(start.R, looped.R);
  EXPECT_GT(spin, 90 * kDeg);
  EXPECT_LT(spin, 120 * kDeg);
  RecordProperty("spin_after_one_loop_deg", std::to_string(spin / kDeg));

  PlannedRun run;
  ASSERT_NO_FATAL_FAILURE(PlanAndValidate(l, std::move(*apt), &run));
  ASSERT_EQ(run.plan.waypoints.size(), 52u);
  for (const PlanWaypoint& w : run.plan.waypoints) EXPECT_TRUE(w.reachable);
  for (const PlanNote& note : run.plan.notes) {
    EXPECT_NE(note.kind, PlanNoteKind::kUnreachable) << note.message;
  }
  std::string all;
  for (const Event& e : run.report.events) {
    EXPECT_NE(e.kind, EventKind::kUnreachable) << Describe(e);
    all += Describe(e) + "\n";
  }
  RecordProperty("events", all);
}

}  // namespace
}  // namespace cellpath::core
