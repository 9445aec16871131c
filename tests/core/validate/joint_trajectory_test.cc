// ValidateJointTrajectory: samples without their plan are checked like planned ones.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <memory>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include "core/cell/cell.h"
#include "core/scene/collision_world.h"
#include "core/toolpath/pose_csv.h"
#include "core/validate/joint_trajectory_validator.h"
#include "core/validate/validation.h"
#include "tests/core/motion/paper_cell.h"
#include "tests/core/validate/planned.h"

namespace cellpath::core {
namespace {

using testing::OptionsFor;
using testing::PaperCell;
using testing::PaperToolpath;

using testing::Planned;
using testing::PlanSampleValidate;

// The planned samples as a client would send them back: t, q (and q̇, q̈ when asked), with
// the move and line PlanToolpath reported.
JointTrajectory FromPlanned(const Planned& p, bool derivatives) {
  JointTrajectory trajectory;
  trajectory.has_velocities = trajectory.has_accelerations = derivatives;
  for (const JointSample& s : p.samples) {
    JointSample bare;
    bare.t = s.t;
    bare.joints.q = s.joints.q;
    if (derivatives) {
      bare.joints.v = s.joints.v;
      bare.joints.a = s.joints.a;
    }
    trajectory.samples.push_back(bare);
    const PlanWaypoint& w = p.plan.waypoints[p.plan.moves[s.move].waypoint];
    trajectory.origins.push_back({w.source_index, w.source_line});
  }
  return trajectory;
}

TEST(JointTrajectoryTest, PlannedTable3PassesLikeThePlannedValidation) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  const Planned p = PlanSampleValidate(PaperCell().context, toolpath, OptionsFor(toolpath), nullptr,
                                       ValidationOptions{});
  JointTrajectory trajectory = FromPlanned(p, true);
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(PaperCell().context, &trajectory, nullptr, ValidationOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->summary.pass);
  // The same events but the planner's own notes (feed_reduced: the schedule's slow-downs,
  // which samples alone cannot tell).
  size_t planned = 0;
  for (const Event& e : p.report.events) planned += e.kind != EventKind::kFeedReduced;
  EXPECT_EQ(r->events.size(), planned);
  for (int j = 0; j < kDof; ++j) {
    EXPECT_DOUBLE_EQ(r->summary.velocity_ratio[j], p.report.summary.velocity_ratio[j]);
    EXPECT_DOUBLE_EQ(r->summary.acceleration_ratio[j], p.report.summary.acceleration_ratio[j]);
    EXPECT_DOUBLE_EQ(r->summary.position_ratio[j], p.report.summary.position_ratio[j]);
    // Jerk by differences of q̈ stays at or below the profile's exact constant jerk.
    EXPECT_LE(r->summary.jerk_ratio[j], p.report.summary.jerk_ratio[j] * 1.05 + 1e-9);
  }
  EXPECT_DOUBLE_EQ(r->summary.cycle_time, p.report.summary.cycle_time);
}

TEST(JointTrajectoryTest, DerivativesFromPositionsMatchThePlannedOnes) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  const Planned p = PlanSampleValidate(PaperCell().context, toolpath, OptionsFor(toolpath), nullptr,
                                       ValidationOptions{});
  JointTrajectory trajectory = FromPlanned(p, false);
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(PaperCell().context, &trajectory, nullptr, ValidationOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  double peak = 0, error = 0;
  for (size_t i = 1; i + 1 < p.samples.size(); ++i) {
    peak = std::max(peak, p.samples[i].joints.v.cwiseAbs().maxCoeff());
    error = std::max(
        error, (trajectory.samples[i].joints.v - p.samples[i].joints.v).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(error, 0.02 * peak);
  for (const Event& e : r->events) {
    EXPECT_NE(e.kind, EventKind::kVelocityLimit) << e.message;
    EXPECT_NE(e.kind, EventKind::kAccelerationLimit) << e.message;
  }
}

TEST(JointTrajectoryTest, VelocityViolationsNameTheSameJointsMovesAndLines) {
  Toolpath toolpath = PaperToolpath("table3.csv");
  MotionOptions options = OptionsFor(toolpath);
  options.feed_override = 2.0;
  options.angular_feed = 40.0;
  options.angular_acceleration = 2000;
  options.angular_jerk = 1e6;
  options.path_acceleration = 50;
  options.path_jerk = 5000;
  options.as_programmed = true;  // the paper's plan: the feed schedule would hold the limits
  const Planned p =
      PlanSampleValidate(PaperCell().context, toolpath, options, nullptr, ValidationOptions{});
  JointTrajectory trajectory = FromPlanned(p, true);
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(PaperCell().context, &trajectory, nullptr, ValidationOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->summary.pass);
  std::vector<const Event*> planned, unplanned;
  for (const Event& e : p.report.events) {
    if (e.kind == EventKind::kVelocityLimit) planned.push_back(&e);
  }
  for (const Event& e : r->events) {
    if (e.kind == EventKind::kVelocityLimit) unplanned.push_back(&e);
  }
  ASSERT_FALSE(planned.empty());
  ASSERT_EQ(planned.size(), unplanned.size());
  for (size_t i = 0; i < planned.size(); ++i) {
    EXPECT_EQ(planned[i]->joint, unplanned[i]->joint);
    EXPECT_EQ(planned[i]->move, unplanned[i]->move);
    EXPECT_EQ(planned[i]->source_line, unplanned[i]->source_line);
    EXPECT_DOUBLE_EQ(planned[i]->value, unplanned[i]->value);
    EXPECT_EQ(planned[i]->message, unplanned[i]->message);
  }
}

// cells/violations with its collision world and the thin_plate toolpath (the cutter clips a
// 1 mm plate between two samples), as both tests below use it.
// A toolpath of cells/violations with the cell's world (thin_plate.csv by default).
struct ThinPlate {
  explicit ThinPlate(const std::string& name = "thin_plate.csv") {
    const std::string dir = std::string(CELLPATH_SOURCE_DIR) + "/cells/violations";
    absl::StatusOr<Cell> loaded = LoadCell(dir);
    EXPECT_TRUE(loaded.ok()) << loaded.status();
    if (!loaded.ok()) return;
    cell = std::make_unique<Cell>(std::move(*loaded));
    ik = MakeIkSolver(cell->robot);
    context.robot = &cell->robot;
    context.ik = ik.get();
    context.X_FT = cell->tool.X_FT;
    absl::StatusOr<SceneDescription> scene = BuildScene(*cell);
    EXPECT_TRUE(scene.ok()) << scene.status();
    if (!scene.ok()) return;
    absl::StatusOr<std::unique_ptr<CollisionWorld>> created =
        CollisionWorld::Create(cell->robot, *scene);
    EXPECT_TRUE(created.ok()) << created.status();
    if (!created.ok()) return;
    world = std::move(*created);
    absl::StatusOr<Toolpath> read = ReadPoseCsv(dir + "/toolpaths/" + name);
    EXPECT_TRUE(read.ok()) << read.status();
    if (!read.ok()) return;
    toolpath = std::move(*read);
    options = cell->motion;
    if (toolpath.feed) options.feed = *toolpath.feed;
  }
  bool ok() const { return world != nullptr && !toolpath.waypoints.empty(); }

  std::unique_ptr<Cell> cell;
  std::unique_ptr<IkSolver> ik;
  PlanContext context;
  std::unique_ptr<CollisionWorld> world;
  Toolpath toolpath;
  MotionOptions options;
};

TEST(JointTrajectoryTest, CollisionBetweenSamplesIsFoundWithLinearJointMotion) {
  // cells/violations thin_plate: the cutter clips a 1 mm plate between two samples that are
  // both clear; joints moving linearly between the samples still hit it.
  ThinPlate plate;
  ASSERT_TRUE(plate.ok());
  const Cell* cell = plate.cell.get();
  const PlanContext& context = plate.context;
  const std::unique_ptr<CollisionWorld>* world = &plate.world;
  const Toolpath* toolpath = &plate.toolpath;
  MotionOptions options = plate.options;
  ValidationOptions validation;
  validation.clearance = cell->validation.clearance;
  const Planned p = PlanSampleValidate(context, *toolpath, options, world->get(), validation);
  JointTrajectory trajectory = FromPlanned(p, true);
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(context, &trajectory, world->get(), validation);
  ASSERT_TRUE(r.ok()) << r.status();
  auto collisions = [](const ValidationReport& report) {
    std::vector<std::string> found;
    for (const Event& e : report.events) {
      if (e.kind == EventKind::kCollision) {
        found.push_back(e.body_a + "|" + e.body_b + "|" + std::to_string(e.move));
      }
    }
    return found;
  };
  ASSERT_FALSE(collisions(p.report).empty());
  EXPECT_EQ(collisions(*r), collisions(p.report));
}

// The closest pair of a group (cell pairs or the robot's own) over the samples, by an
// independent search: CheckState at every sample measures every pair within its margin.
struct BruteClearance {
  double distance = std::numeric_limits<double>::infinity();
  std::string pair;
};
BruteClearance BruteForce(const CollisionWorld& world, const std::vector<JointSample>& samples,
                          bool self, double within) {
  CollisionChecker checker(world);
  std::vector<Contact> contacts;
  BruteClearance best;
  for (const JointSample& s : samples) {
    if (s.flags & kSampleUnreachable) continue;
    checker.CheckState(s.joints.q, within, &contacts);
    for (const Contact& contact : contacts) {
      const BodyInfo& a = world.bodies()[contact.body_a];
      const BodyInfo& b = world.bodies()[contact.body_b];
      if ((a.frame >= 0 && b.frame >= 0) != self || !(contact.distance < best.distance)) continue;
      best.distance = std::max(contact.distance, 0.0);
      best.pair = a.name + "|" + b.name;
    }
  }
  return best;
}

TEST(JointTrajectoryTest, TheMinimumClearanceIsTheSameExactOneForAPlanAndItsSamples) {
  // The planned validation sweeps the plan between samples, the trajectory validation the
  // joints linearly: their bounds and the queries they make differ, but each group's
  // minimum clearance at the samples is exact in both (to 1% and 0.1 mm), so they agree,
  // and an independent search over every sample and pair finds the same minimum.
  const auto resolution = [](double d) { return 0.01 * d + 1e-4; };
  // The cutter 6 mm above the table (the robot's own pairs by default: within the margin);
  // the wrist's links 27.5 mm apart and the holder 60 mm from the block; a pass through the
  // wrist singularity.
  struct Case {
    const char* name;
    ClearanceHorizons horizons;
  };
  for (const Case& test :
       {Case{"clean_tight_clearance.csv", {0.03, 0}}, Case{"feed_held.csv", {0.1, 0.05}},
        Case{"wrist_singularity.csv", {0.15, 0.05}}}) {
    const char* name = test.name;
    SCOPED_TRACE(name);
    ThinPlate c(name);
    ASSERT_TRUE(c.ok());
    ValidationOptions validation = ToValidationOptions(c.cell->validation);
    validation.clearance_horizons = test.horizons;
    const Planned p =
        PlanSampleValidate(c.context, c.toolpath, c.options, c.world.get(), validation);
    JointTrajectory trajectory = FromPlanned(p, true);
    absl::StatusOr<ValidationReport> r =
        ValidateJointTrajectory(c.context, &trajectory, c.world.get(), validation);
    ASSERT_TRUE(r.ok()) << r.status();
    for (const bool self : {false, true}) {
      SCOPED_TRACE(self ? "the robot's own pairs" : "cell pairs");
      if (self && !(test.horizons.self > validation.clearance)) continue;
      const ClearanceSummary& planned =
          self ? p.report.summary.self_clearance : p.report.summary.clearance;
      const ClearanceSummary& sampled = self ? r->summary.self_clearance : r->summary.clearance;
      ASSERT_TRUE(planned.exact);
      ASSERT_TRUE(sampled.exact);
      ASSERT_GT(planned.distance, 0.0);
      EXPECT_NEAR(planned.distance, sampled.distance, resolution(planned.distance));
      EXPECT_LE(planned.at_least, planned.distance);
      EXPECT_GE(planned.at_least, planned.distance - resolution(planned.distance));
      const BruteClearance brute =
          BruteForce(*c.world, p.samples, self, planned.distance * 1.02 + 1e-3);
      for (const ClearanceSummary* reported : {&planned, &sampled}) {
        EXPECT_LE(brute.distance, reported->distance + 1e-12) << brute.pair;
        EXPECT_GE(brute.distance, reported->distance - resolution(reported->distance))
            << brute.pair << " against " << reported->body_a << "|" << reported->body_b;
      }
    }
  }
}

TEST(JointTrajectoryTest, BeyondTheHorizonTheClearanceIsABoundThatHolds) {
  ThinPlate c("feed_held.csv");
  ASSERT_TRUE(c.ok());
  ValidationOptions validation = ToValidationOptions(c.cell->validation);
  validation.clearance_horizons = {0.1, 0.05};
  const Planned exact =
      PlanSampleValidate(c.context, c.toolpath, c.options, c.world.get(), validation);
  const ClearanceSummary measured[2] = {exact.report.summary.clearance,
                                        exact.report.summary.self_clearance};
  ASSERT_TRUE(measured[0].exact && measured[1].exact);
  // Horizons between the margin and the true minimum: only the bounds are known, and they
  // hold.
  validation.clearance_horizons.cell = 0.5 * (measured[0].distance + validation.clearance);
  validation.clearance_horizons.self = 0.5 * (measured[1].distance + validation.clearance);
  const Planned bound =
      PlanSampleValidate(c.context, c.toolpath, c.options, c.world.get(), validation);
  const ClearanceSummary bounded[2] = {bound.report.summary.clearance,
                                       bound.report.summary.self_clearance};
  for (int g = 0; g < 2; ++g) {
    SCOPED_TRACE(g);
    EXPECT_FALSE(bounded[g].exact);
    EXPECT_EQ(bounded[g].at_least,
              g == 0 ? validation.clearance_horizons.cell : validation.clearance_horizons.self);
    EXPECT_GE(measured[g].distance, bounded[g].at_least);
  }
  // The default horizons: both groups within the margin only.
  ValidationOptions defaults = ToValidationOptions(c.cell->validation);
  defaults.clearance_horizons = ClearanceHorizons{};
  const Planned by_default =
      PlanSampleValidate(c.context, c.toolpath, c.options, c.world.get(), defaults);
  EXPECT_FALSE(by_default.report.summary.self_clearance.exact);
  EXPECT_EQ(by_default.report.summary.self_clearance.at_least, c.cell->validation.clearance);
  EXPECT_FALSE(by_default.report.summary.clearance.exact);
  EXPECT_EQ(by_default.report.summary.clearance.at_least, c.cell->validation.clearance);
  // The cell's own: cells/violations measures its cell pairs within 10 mm, short of this
  // path's minimum, so its bound is that horizon.
  const double cell_horizon = c.cell->validation.clearance_horizons.cell;
  ASSERT_GT(cell_horizon, c.cell->validation.clearance);
  ASSERT_GT(measured[0].distance, cell_horizon);
  const Planned by_cell = PlanSampleValidate(c.context, c.toolpath, c.options, c.world.get(),
                                             ToValidationOptions(c.cell->validation));
  EXPECT_FALSE(by_cell.report.summary.clearance.exact);
  EXPECT_EQ(by_cell.report.summary.clearance.at_least, cell_horizon);
  EXPECT_EQ(by_cell.report.summary.self_clearance.at_least, c.cell->validation.clearance);
}

// q̇ from q (or q̈ from q̇) over a whole vector, written out independently of the validator:
// the derivative of the parabola through each sample and its neighbours, one-sided at the
// ends.
std::vector<Joints> Derivative(const std::vector<JointSample>& s, bool of_velocity) {
  const auto x = [&](size_t i) { return of_velocity ? s[i].joints.v : s[i].joints.q; };
  std::vector<Joints> d(s.size(), Joints::Zero());
  const size_t n = s.size();
  for (size_t i = 0; n > 1 && i < n; ++i) {
    if (i == 0) {
      d[i] = (x(1) - x(0)) / (s[1].t - s[0].t);
    } else if (i + 1 == n) {
      d[i] = (x(i) - x(i - 1)) / (s[i].t - s[i - 1].t);
    } else {
      const double h1 = s[i].t - s[i - 1].t, h2 = s[i + 1].t - s[i].t;
      d[i] = -h2 / (h1 * (h1 + h2)) * x(i - 1) + (h2 - h1) / (h1 * h2) * x(i) +
             h1 / (h2 * (h1 + h2)) * x(i + 1);
    }
  }
  return d;
}

TEST(JointTrajectoryTest, StreamedInPiecesOfAnySizeItEqualsTheWholeVector) {
  // cells/violations thin_plate at 0.1 ms: several blocks, a collision between samples.
  ThinPlate plate;
  ASSERT_TRUE(plate.ok());
  const Cell* cell = plate.cell.get();
  const PlanContext& context = plate.context;
  const std::unique_ptr<CollisionWorld>* world = &plate.world;
  const Toolpath* toolpath = &plate.toolpath;
  MotionOptions options = plate.options;
  options.period = 0.0001;
  ValidationOptions validation;
  validation.clearance = cell->validation.clearance;
  const Planned p = PlanSampleValidate(context, *toolpath, options, world->get(), validation);
  ASSERT_GT(p.samples.size(), 3 * kValidationBlock);
  for (const bool derivatives : {false, true}) {
    JointTrajectory whole = FromPlanned(p, derivatives);
    const std::vector<JointSample> sent = whole.samples;
    absl::StatusOr<ValidationReport> reference =
        ValidateJointTrajectory(context, &whole, world->get(), validation);
    ASSERT_TRUE(reference.ok()) << reference.status();
    ASSERT_GT(reference->summary.counts[static_cast<int>(EventKind::kCollision)], 0);
    if (!derivatives) {
      // The validated samples carry the derivatives of the whole vector, block edges included.
      const std::vector<Joints> v = Derivative(sent, false);
      for (size_t i = 0; i < sent.size(); ++i) {
        ASSERT_LT((whole.samples[i].joints.v - v[i]).norm(), 1e-9 * (1 + v[i].norm())) << i;
      }
      const std::vector<Joints> a = Derivative(whole.samples, true);
      for (size_t i = 0; i < sent.size(); ++i) {
        ASSERT_LT((whole.samples[i].joints.a - a[i]).norm(), 1e-9 * (1 + a[i].norm())) << i;
      }
      // The jerk is the change of q̈ to the next sample, across block edges too.
      for (int j = 0; j < kDof; ++j) {
        double worst = 0;
        for (size_t i = 0; i + 1 < sent.size(); ++i) {
          worst = std::max(worst, std::abs(a[i + 1][j] - a[i][j]) / (sent[i + 1].t - sent[i].t));
        }
        const double ratio = worst / cell->robot.joints()[static_cast<size_t>(j)].limits.jerk;
        EXPECT_NEAR(reference->summary.jerk_ratio[static_cast<size_t>(j)], ratio, 1e-6 * ratio)
            << j;
      }
    }
    std::mt19937 random(derivatives ? 11 : 12);
    for (int round = 0; round < 4; ++round) {
      JointTrajectoryValidator validator(context, derivatives, derivatives, world->get(),
                                         validation);
      std::vector<JointSample> validated;
      validator.set_validated_samples([&](std::span<const JointSample> block) {
        validated.insert(validated.end(), block.begin(), block.end());
      });
      std::vector<Event> events;
      for (size_t first = 0; first < sent.size();) {
        const size_t n =
            std::min<size_t>(sent.size() - first, 1 + random() % (round == 0 ? 3 : 2500));
        std::vector<JointSample> piece(sent.begin() + static_cast<std::ptrdiff_t>(first),
                                       sent.begin() + static_cast<std::ptrdiff_t>(first + n));
        for (size_t i = 0; i < n; ++i) {
          piece[i].source_index = whole.origins[first + i].move;
          piece[i].source_line = whole.origins[first + i].source_line;
        }
        ASSERT_TRUE(validator.Add(piece).ok());
        validator.TakeEvents(&events);
        first += n;
      }
      absl::StatusOr<ValidationSummary> summary = validator.Finish(&events);
      ASSERT_TRUE(summary.ok()) << summary.status();
      ASSERT_EQ(events.size(), reference->events.size());
      for (size_t i = 0; i < events.size(); ++i) {
        EXPECT_EQ(events[i].kind, reference->events[i].kind) << i;
        EXPECT_EQ(events[i].t_start, reference->events[i].t_start) << i;
        EXPECT_EQ(events[i].t_end, reference->events[i].t_end) << i;
        EXPECT_EQ(events[i].value, reference->events[i].value) << i;
        EXPECT_EQ(events[i].move, reference->events[i].move) << i;
        EXPECT_EQ(events[i].source_line, reference->events[i].source_line) << i;
        EXPECT_EQ(events[i].body_a, reference->events[i].body_a) << i;
        EXPECT_EQ(events[i].message, reference->events[i].message) << i;
      }
      EXPECT_EQ(summary->errors, reference->summary.errors);
      EXPECT_EQ(summary->min_clearance, reference->summary.min_clearance);
      EXPECT_EQ(summary->jerk_ratio, reference->summary.jerk_ratio);
      EXPECT_EQ(summary->acceleration_ratio, reference->summary.acceleration_ratio);
      EXPECT_EQ(summary->exact_collision_queries, reference->summary.exact_collision_queries);
      ASSERT_EQ(validated.size(), sent.size());
      for (size_t i = 0; i < sent.size(); ++i) {
        ASSERT_EQ(validated[i].joints.a, whole.samples[i].joints.a) << i;
        ASSERT_EQ(validated[i].flags, whole.samples[i].flags) << i;
      }
    }
  }
}

TEST(JointTrajectoryTest, AJointJumpBetweenSamplesIsAConfigurationChangeError) {
  JointTrajectory trajectory;
  for (int i = 0; i < 20; ++i) {
    JointSample s;
    s.t = 0.004 * i;
    s.joints.q << 0.1, -1.2, 1.6, 0.3, 0.6, 0.3;
    if (i >= 10) s.joints.q[3] += 1.0;  // 57 deg in one step
    trajectory.samples.push_back(s);
  }
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(PaperCell().context, &trajectory, nullptr, ValidationOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  bool jump = false;
  for (const Event& e : r->events) {
    if (e.kind == EventKind::kConfigurationChange && e.severity == Severity::kError) {
      jump = true;
      EXPECT_EQ(e.move, -1);
      EXPECT_NE(e.message.find("joint jump"), std::string::npos) << e.message;
    }
  }
  EXPECT_TRUE(jump);
  EXPECT_FALSE(r->summary.pass);
}

TEST(JointTrajectoryTest, BadSamplesAreInvalidArgumentsNamingTheSample) {
  auto make = [](int n) {
    JointTrajectory trajectory;
    for (int i = 0; i < n; ++i) {
      JointSample s;
      s.t = 0.004 * i;
      s.joints.q << 0.1, -1.2, 1.6, 0.3, 0.6, 0.3;
      trajectory.samples.push_back(s);
    }
    return trajectory;
  };
  const ValidationOptions options;
  JointTrajectory empty = make(0);
  absl::StatusOr<ValidationReport> r =
      ValidateJointTrajectory(PaperCell().context, &empty, nullptr, options);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);

  JointTrajectory nan = make(5);
  nan.samples[3].joints.q[2] = std::nan("");
  r = ValidateJointTrajectory(PaperCell().context, &nan, nullptr, options);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("samples[3].q[2]"), std::string::npos) << r.status();

  JointTrajectory unsorted = make(5);
  unsorted.samples[4].t = unsorted.samples[2].t;
  r = ValidateJointTrajectory(PaperCell().context, &unsorted, nullptr, options);
  EXPECT_NE(r.status().message().find("samples[4].t"), std::string::npos) << r.status();

  JointTrajectory origins = make(5);
  origins.origins.resize(2);
  r = ValidateJointTrajectory(PaperCell().context, &origins, nullptr, options);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(JointTrajectoryTest, AFiredInterruptStopsTheValidation) {
  const Toolpath toolpath = PaperToolpath("table3.csv");
  const Planned p = PlanSampleValidate(PaperCell().context, toolpath, OptionsFor(toolpath), nullptr,
                                       ValidationOptions{});
  JointTrajectory trajectory = FromPlanned(p, true);
  std::atomic<bool> cancelled{true};
  const Interrupt interrupt(Interrupt::Clock::time_point::max(), &cancelled);
  absl::StatusOr<ValidationReport> r = ValidateJointTrajectory(
      PaperCell().context, &trajectory, nullptr, ValidationOptions{}, &interrupt);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kCancelled);
  std::vector<JointSample> samples = p.samples;
  const Interrupt past(Interrupt::Clock::now());
  absl::StatusOr<ValidationReport> planned =
      ValidateTrajectory(p.plan, &samples, nullptr, ValidationOptions{}, &past);
  EXPECT_EQ(planned.status().code(), absl::StatusCode::kDeadlineExceeded);
}

}  // namespace
}  // namespace cellpath::core
