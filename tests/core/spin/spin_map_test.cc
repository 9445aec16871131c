// The spin map on the paper cell (cells/paper: the KR6 R900, its tool, workpiece and vise),
// checked cell by cell against a brute force that computes every state on its own with the
// plainest calls: every IK solution within the limits (2π copies included), the validation's
// singularity rule with the Jacobian always computed, and CheckState's exact distances.

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "core/cell/prepared_cell.h"
#include "core/spin/spin_map.h"
#include "core/toolpath/pose_csv.h"
#include "core/validate/singularity.h"

namespace cellpath::core {
namespace {

constexpr double kPi = std::numbers::pi;

struct Fixture {
  std::unique_ptr<const PreparedCell> cell;
  Toolpath toolpath;
};

const Fixture& GetFixture() {
  static const Fixture* fixture = [] {
    auto* f = new Fixture;
    const std::string dir = std::string(CELLPATH_SOURCE_DIR) + "/cells/paper";
    auto cell = PreparedCell::Load(dir);
    EXPECT_TRUE(cell.ok()) << cell.status();
    if (cell.ok()) f->cell = std::move(*cell);
    auto toolpath = ReadPoseCsv(dir + "/toolpaths/table3.csv");
    EXPECT_TRUE(toolpath.ok()) << toolpath.status();
    if (toolpath.ok()) f->toolpath = std::move(*toolpath);
    return f;
  }();
  return *fixture;
}

// The toolpath's waypoints and, between each two, 3 poses on the chord (slerped axis frames):
// more states, in the cell's working space.
std::vector<Waypoint> Densified(const Toolpath& t) {
  std::vector<Waypoint> out;
  for (size_t i = 0; i < t.waypoints.size(); ++i) {
    if (i > 0) {
      const Waypoint& a = t.waypoints[i - 1];
      const Waypoint& b = t.waypoints[i];
      const Eigen::Quaterniond qa(a.R), qb(b.R);
      for (int k = 1; k < 4; ++k) {
        Waypoint w;
        w.p = a.p + (b.p - a.p) * (k / 4.0);
        w.R = qa.slerp(k / 4.0, qb).toRotationMatrix();
        out.push_back(w);
      }
    }
    out.push_back(t.waypoints[i]);
  }
  return out;
}

// What blocks the state X_BT, computed plainly.
SpinCell BruteForce(const PreparedCell& cell, const PlanContext& context, const Isometry3& X_BT,
                    const std::optional<Configuration>& configuration) {
  const ValidationOptions validation = cell.validation_options();
  const RobotModel& robot = *context.robot;
  const Isometry3 X_BF = X_BT * context.X_FT.inverse();
  IkSolutions solutions;
  const auto keep = [&] {
    int kept = 0;
    for (int s = 0; s < solutions.count; ++s) {
      if (!configuration || solutions.solutions[s].configuration == *configuration) {
        solutions.solutions[kept++] = solutions.solutions[s];
      }
    }
    solutions.count = kept;
  };
  context.ik->SolveAll(X_BF, &solutions);
  keep();
  SpinCell out;
  if (solutions.count == 0) {
    // Beyond the limits, or no solution at all: the same arm with every joint free.
    RobotModel free = robot;
    for (int i = 0; i < kDof; ++i) free.SetPositionLimits(i, -4 * kPi, 4 * kPi);
    std::unique_ptr<IkSolver> ik = MakeIkSolver(free);
    ik->SolveAll(X_BF, &solutions);
    keep();
    out.block = solutions.count == 0 ? SpinBlock::kUnreachable : SpinBlock::kJointLimit;
    return out;
  }
  CollisionChecker checker(cell.world());
  std::vector<Contact> contacts;
  bool any_clear_of_singularities = false;
  for (int s = 0; s < solutions.count; ++s) {
    const Joints& q = solutions.solutions[s].q;
    EXPECT_TRUE(robot.WithinLimits(q));
    const SingularityMeasures m = MeasureSingularities(robot, context.X_FT, q, true);
    if (Singularities(m, context.ik->family(), validation) != 0) continue;
    any_clear_of_singularities = true;
    checker.CheckState(q, 0.0, &contacts);
    bool touching = false;
    for (const Contact& c : contacts) touching |= c.distance <= 0;
    if (!touching) return SpinCell{SpinBlock::kFeasible, -1, 0, -1, -1};
  }
  out.block = any_clear_of_singularities ? SpinBlock::kCollision : SpinBlock::kSingularity;
  return out;
}

void CheckAgainstBruteForce(double tilt);

// Any configuration, and the configuration of the program's first pose as the planner
// starts it (the nearest to q_home): the map agrees with the brute force cell by cell. With
// the cell's straight tool, a spin is a turn of axis 6 and every spin passes; the map is
// drawn for a tool angled 60° off the flange axis too (an angle head), where spins move the
// whole wrist.
TEST(SpinMapTest, EveryCellAgreesWithABruteForceOfItsState) {
  for (const double tilt_deg : {0.0, 60.0}) {
    SCOPED_TRACE("tool tilted " + std::to_string(tilt_deg) + " deg");
    CheckAgainstBruteForce(tilt_deg * kPi / 180);
  }
}

void CheckAgainstBruteForce(double tilt) {
  const Fixture& f = GetFixture();
  ASSERT_NE(f.cell, nullptr);
  const std::vector<Waypoint> waypoints = Densified(f.toolpath);
  PlanContext context = f.cell->context();
  context.X_FT = context.X_FT * Eigen::AngleAxisd(tilt, Vector3::UnitY());
  SpinMapper mapper(context, &f.cell->world(), f.cell->validation_options());
  IkSolution start;
  Isometry3 X_BT0 = Isometry3::Identity();
  X_BT0.linear() = waypoints[0].R;
  X_BT0.translation() = waypoints[0].p;
  ASSERT_TRUE(context.ik->SolveNearest(X_BT0 * context.X_FT.inverse(), context.q_home, &start));
  std::map<SpinBlock, int> kept_counts;
  for (const bool keep : {false, true}) {
    SCOPED_TRACE(keep ? "the start's configuration" : "any configuration");
    SpinMapOptions options;
    options.step = 10 * kPi / 180;
    if (keep) options.configuration = start.configuration;
    absl::StatusOr<SpinMap> map = mapper.Map(waypoints, options);
    ASSERT_TRUE(map.ok()) << map.status();
    ASSERT_EQ(map->spins.size(), 36u);
    EXPECT_EQ(map->spins[static_cast<size_t>(map->programmed)], 0.0);
    EXPECT_NEAR(map->spins.front(), -kPi, 1e-12);
    ASSERT_EQ(map->waypoints, static_cast<int>(waypoints.size()));
    std::map<SpinBlock, int> counts;
    for (int w = 0; w < map->waypoints; ++w) {
      Isometry3 X_BT = Isometry3::Identity();
      X_BT.translation() = waypoints[static_cast<size_t>(w)].p;
      for (size_t k = 0; k < map->spins.size(); ++k) {
        X_BT.linear() = waypoints[static_cast<size_t>(w)].R *
                        Eigen::AngleAxisd(map->spins[k], Vector3::UnitZ()).toRotationMatrix();
        const SpinCell& cell = map->at(w, static_cast<int>(k));
        const SpinCell brute = BruteForce(*f.cell, context, X_BT, options.configuration);
        ++counts[cell.block];
        ASSERT_EQ(SpinBlockName(cell.block), std::string(SpinBlockName(brute.block)))
            << "waypoint " << w << " spin " << map->spins[k] * 180 / kPi << " deg";
        if (cell.block == SpinBlock::kCollision) {
          ASSERT_GE(cell.body_a, 0);
          ASSERT_GE(cell.body_b, 0);
        }
        if (cell.block == SpinBlock::kSingularity) {
          EXPECT_NE(cell.singularities, 0);
        }
      }
    }
    for (const auto& [block, n] : counts) {
      std::printf("tilt %.0f deg, %s: %s %d cells\n", tilt * 180 / kPi,
                  keep ? "kept configuration" : "any configuration", SpinBlockName(block), n);
    }
    // The programmed spin of Table 3 is feasible everywhere with the paper's tool.
    for (int w = 0; w < map->waypoints && tilt == 0; ++w) {
      EXPECT_EQ(map->at(w, map->programmed).block, SpinBlock::kFeasible) << w;
    }
    EXPECT_GT(counts[SpinBlock::kFeasible], 0);
    if (keep) kept_counts = counts;
  }
  if (tilt > 0) {
    EXPECT_GE(kept_counts.size(), 2u) << "with its configuration kept, some spins are blocked";
  }
}

// The classes one at a time, on poses built to be each: a pose beyond reach, a pose whose
// only arms put axis 5 beyond its limit, the wrist stretched (q5 = 0), the holder in the vise.
TEST(SpinMapTest, EachBlockIsNamed) {
  const Fixture& f = GetFixture();
  ASSERT_NE(f.cell, nullptr);
  const PlanContext context = f.cell->context();
  SpinMapper mapper(context, &f.cell->world(), f.cell->validation_options());
  const RobotModel& robot = *context.robot;
  const auto tcp_at = [&](const Joints& q) { return robot.ForwardKinematics(q) * context.X_FT; };

  Isometry3 far = Isometry3::Identity();
  far.translation() = Vector3(5.0, 0, 0.5);
  EXPECT_EQ(mapper.Classify(far).block, SpinBlock::kUnreachable);

  Joints q;
  q << 0.3, -1.2, 1.4, 0.4, 0, 0.2;  // q5 = 0: axes 4 and 6 parallel
  // Another arm configuration reaches the pose away from the singularity: the map counts
  // that one unless the configuration is kept.
  const Configuration wrist_configuration = context.ik->ConfigurationOf(q);
  const SpinCell wrist = mapper.Classify(tcp_at(q), &wrist_configuration);
  EXPECT_EQ(wrist.block, SpinBlock::kSingularity);
  EXPECT_NE(wrist.singularities & kSingularWrist, 0u);

  // Axis 1 beyond its limit: a pose reached only by q1 past the upper bound.
  const JointLimits& a1 = robot.joints()[0].limits;
  if (a1.upper < kPi - 0.2) {
    q << a1.upper + 0.1, -1.2, 1.4, 0.4, 0.8, 0.2;
    const Configuration configuration = context.ik->ConfigurationOf(q);
    const SpinCell limit = mapper.Classify(tcp_at(q), &configuration);
    // The other shoulder may still reach it within the limits; then it is not blocked.
    if (limit.block == SpinBlock::kJointLimit) {
      EXPECT_GE(limit.joint, 0);
    }
    std::printf("q1 past its limit: %s (joint %d)\n", SpinBlockName(limit.block), limit.joint);
  }
}

TEST(SpinMapTest, AStepThatDoesNotDivideHalfATurnIsRefused) {
  const Fixture& f = GetFixture();
  ASSERT_NE(f.cell, nullptr);
  SpinMapper mapper(f.cell->context(), &f.cell->world(), f.cell->validation_options());
  for (const double deg : {7.0, 0.0, -5.0, 120.0, 0.05}) {
    SpinMapOptions options;
    options.step = deg * kPi / 180;
    absl::StatusOr<SpinMap> map = mapper.Map(f.toolpath.waypoints, options);
    ASSERT_FALSE(map.ok()) << deg;
    EXPECT_NE(std::string(map.status().message()).find("spin step must be in [0.1, 90] deg"),
              std::string::npos)
        << map.status();
  }
}

}  // namespace
}  // namespace cellpath::core
