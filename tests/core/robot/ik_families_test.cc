// The IK families behind IkSolver: which family a robot gets and why, the three-parallel
// (UR type) analytic solver on a UR5e built from its published DH parameters and on the same
// arm written with rotated joint frames and negative axes, and the numeric fallback against
// the analytic solvers and against brute force.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>
#include "core/robot/ik_solver.h"
#include "tests/core/robot/test_robots.h"

namespace cellpath::core {
namespace {

using testing::AngleError;
using testing::kPi;
using testing::LoadSpec;
using testing::PositionError;
using testing::RandomJoints;
using testing::RobotSpec;

// The largest |a_i − b_i| with each difference taken modulo 2π.
double WrappedDistance(const Joints& a, const Joints& b) {
  double distance = 0;
  for (int i = 0; i < kDof; ++i) {
    distance = std::max(distance, std::abs(std::remainder(a[i] - b[i], 2 * kPi)));
  }
  return distance;
}

// The solutions modulo 2π (one representative each).
std::vector<IkSolution> Distinct(const IkSolutions& solutions, double tolerance = 1e-6) {
  std::vector<IkSolution> out;
  for (int s = 0; s < solutions.count; ++s) {
    bool seen = false;
    for (const IkSolution& o : out)
      seen |= WrappedDistance(o.q, solutions.solutions[s].q) < tolerance;
    if (!seen) out.push_back(solutions.solutions[s]);
  }
  return out;
}

// How near q is to the three-parallel family's singularities (the smallest singular value of
// the flange Jacobian): the branches that coincide there may be reported once.
double SigmaMin(const RobotModel& robot, const Joints& q) {
  const Jacobian J = robot.TcpJacobian(q, Isometry3::Identity());
  const Eigen::Matrix<double, 6, 6> JtJ = J.transpose() * J;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(JtJ, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, eigen.eigenvalues()[0]));
}

RobotSpec Ur5eRewritten() { return testing::RewrittenSpec(testing::Ur5eDhSpec(), 11, {0, 2, 4}); }

// An arm in neither analytic family: the UR5e with axis 4 tilted by 1 mrad about x.
RobotSpec TiltedUr5e() {
  RobotSpec spec = testing::Ur5eDhSpec();
  spec.name = "ur5e_tilted";
  spec.joints[3].axis = Vector3(0, -std::sin(1e-3), std::cos(1e-3));
  return spec;
}

TEST(IkFamiliesTest, MakeIkSolverPicksTheFamilyAndSaysWhy) {
  auto kr6 = LoadSpec(testing::Kr6Spec());
  auto ur5e = LoadSpec(testing::Ur5eDhSpec());
  auto rewritten = LoadSpec(Ur5eRewritten());
  auto tilted = LoadSpec(TiltedUr5e());
  ASSERT_TRUE(kr6 && ur5e && rewritten && tilted);
  EXPECT_EQ(MakeIkSolver(*kr6)->family(), IkFamily::kOpw);
  for (const RobotModel* robot : {ur5e.get(), rewritten.get()}) {
    const std::unique_ptr<IkSolver> ik = MakeIkSolver(*robot);
    EXPECT_EQ(ik->family(), IkFamily::kThreeParallel) << robot->name() << ": " << ik->reason();
    EXPECT_STREQ(ik->family_name(), "three_parallel");
    EXPECT_TRUE(ik->has_configurations());
  }
  const std::unique_ptr<IkSolver> numeric = MakeIkSolver(*tilted);
  EXPECT_EQ(numeric->family(), IkFamily::kNumeric);
  EXPECT_FALSE(numeric->has_configurations());
  EXPECT_EQ(numeric->ConfigurationOf(Joints::Constant(0.3)), Configuration{});
  // |z2×z4| = sin(1 mrad).
  EXPECT_NE(numeric->reason().find("numeric: not OPW (axes 4 and 5 are not perpendicular: "
                                   "|z4·z5| = 0.001"),
            std::string::npos)
      << numeric->reason();
  EXPECT_NE(numeric->reason().find(
                "and not three-parallel (axes 2 and 4 are not parallel: |z2×z4| = 0.001)"),
            std::string::npos)
      << numeric->reason();
}

struct RoundTripResult {
  int missed = 0;           // q not among the solutions (modulo 2π)
  int missed_far = 0;       // ... with the arm far from any singularity (σ_min > 1e-3)
  int eight = 0;            // poses with 8 distinct branches
  int flag_mismatch = 0;    // ConfigurationOf(solution) ≠ its tag, away from singularities
  double max_position = 0;  // over every solution returned [m]
  double max_angle = 0;     // [rad]
  double max_limit_excess = 0;
};

// Random q within limits → FK → SolveAll: every solution reproduces the pose and is within the
// limits; q is among them modulo 2π; the tags equal ConfigurationOf.
RoundTripResult RoundTrip(const RobotModel& robot, const IkSolver& ik, int count, uint32_t seed) {
  std::mt19937 engine(seed);
  RoundTripResult result;
  IkSolutions solutions;
  for (int n = 0; n < count; ++n) {
    const Joints q = RandomJoints(robot, &engine);
    const Isometry3 X = robot.ForwardKinematics(q);
    ik.SolveAll(X, &solutions);
    bool found = false;
    for (int s = 0; s < solutions.count; ++s) {
      const IkSolution& solution = solutions.solutions[s];
      const Isometry3 X_s = robot.ForwardKinematics(solution.q);
      result.max_position = std::max(result.max_position, PositionError(X_s, X));
      result.max_angle = std::max(result.max_angle, AngleError(X_s, X));
      if (!robot.WithinLimits(solution.q)) result.max_limit_excess = 1;
      found |= WrappedDistance(solution.q, q) < 1e-7;
    }
    const double sigma = SigmaMin(robot, q);
    if (!found) {
      ++result.missed;
      if (sigma > 1e-3) ++result.missed_far;
    }
    const std::vector<IkSolution> distinct = Distinct(solutions);
    if (distinct.size() == 8) ++result.eight;
    for (const IkSolution& solution : distinct) {
      if (SigmaMin(robot, solution.q) > 1e-3 &&
          ik.ConfigurationOf(solution.q) != solution.configuration) {
        ++result.flag_mismatch;
      }
    }
  }
  return result;
}

TEST(IkFamiliesTest, ThreeParallelRoundTripsOnAHundredThousandPoses) {
  auto robot = LoadSpec(testing::Ur5eDhSpec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik = MakeIkSolver(*robot);
  ASSERT_EQ(ik->family(), IkFamily::kThreeParallel) << ik->reason();
  const int count = 100000;
  const RoundTripResult r = RoundTrip(*robot, *ik, count, 2026);
  std::printf(
      "[ stats    ] UR5e: %d/%d missed (%d far from singularities), %d with 8 branches, "
      "max error %.3g m %.3g rad\n",
      r.missed, count, r.missed_far, r.eight, r.max_position, r.max_angle);
  EXPECT_LE(r.max_position, 1e-9);
  EXPECT_LE(r.max_angle, 1e-9);
  EXPECT_EQ(r.max_limit_excess, 0);
  EXPECT_EQ(r.missed_far, 0);
  EXPECT_LE(r.missed, count / 10000);
  EXPECT_EQ(r.flag_mismatch, 0);
}

TEST(IkFamiliesTest, ThreeParallelRoundTripsWithRotatedFramesAndNegativeAxes) {
  auto robot = LoadSpec(Ur5eRewritten());
  auto original = LoadSpec(testing::Ur5eDhSpec());
  ASSERT_TRUE(robot && original);
  // The rewritten URDF moves as the original with joints 1, 3, 5 negated.
  const Joints q = (Joints() << 0.3, -1.1, 0.7, 0.4, -0.9, 2.1).finished();
  const Joints q_flipped = (Joints() << -0.3, -1.1, -0.7, 0.4, 0.9, 2.1).finished();
  EXPECT_LT(PositionError(robot->ForwardKinematics(q_flipped), original->ForwardKinematics(q)),
            1e-12);
  const std::unique_ptr<IkSolver> ik = MakeIkSolver(*robot);
  ASSERT_EQ(ik->family(), IkFamily::kThreeParallel) << ik->reason();
  const int count = 20000;
  const RoundTripResult r = RoundTrip(*robot, *ik, count, 7);
  std::printf(
      "[ stats    ] rewritten UR5e: %d/%d missed (%d far), %d with 8 branches, max error "
      "%.3g m %.3g rad\n",
      r.missed, count, r.missed_far, r.eight, r.max_position, r.max_angle);
  EXPECT_LE(r.max_position, 1e-9);
  EXPECT_LE(r.max_angle, 1e-9);
  EXPECT_EQ(r.missed_far, 0);
  EXPECT_LE(r.missed, count / 1000);
  EXPECT_EQ(r.flag_mismatch, 0);
}

// Every branch: the 8 flag combinations of a pose are 8 different solutions, and each flag is
// the one that changes between the two solutions of its subproblem.
TEST(IkFamiliesTest, ThreeParallelHasAllEightBranchesWithDistinctFlags) {
  auto robot = LoadSpec(testing::Ur5eDhSpec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik = MakeIkSolver(*robot);
  std::mt19937 engine(3);
  IkSolutions solutions;
  int eight = 0;
  const int count = 2000;
  for (int n = 0; n < count; ++n) {
    const Joints q = RandomJoints(*robot, &engine);
    ik->SolveAll(robot->ForwardKinematics(q), &solutions);
    const std::vector<IkSolution> distinct = Distinct(solutions);
    ASSERT_LE(distinct.size(), 8u);
    if (distinct.size() != 8) continue;
    ++eight;
    int mask = 0;
    for (const IkSolution& s : distinct) {
      const Configuration& c = s.configuration;
      mask |= 1 << ((c.shoulder > 0 ? 4 : 0) + (c.elbow > 0 ? 2 : 0) + (c.wrist > 0 ? 1 : 0));
    }
    EXPECT_EQ(mask, 0xff) << "pose " << n;
  }
  std::printf("[ stats    ] UR5e: %d/%d random poses have 8 branches\n", eight, count);
  // A random reachable pose of a UR arm has 8 branches unless the elbow cannot reach for some
  // shoulder/wrist combination; most poses have all 8.
  EXPECT_GE(eight, count / 2);
}

// With joints 1–5 within a turn and joint 6 over ±2π, every branch comes with exactly its
// two copies of q6.
TEST(IkFamiliesTest, ThreeParallelReturnsTheTwoPiCopies) {
  RobotSpec spec = testing::Ur5eDhSpec();
  for (int i = 0; i < 5; ++i) {
    spec.joints[i].lower = -3.1;
    spec.joints[i].upper = 3.1;
  }
  auto robot = LoadSpec(spec);
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik = MakeIkSolver(*robot);
  ASSERT_EQ(ik->family(), IkFamily::kThreeParallel);
  std::mt19937 engine(5);
  IkSolutions solutions;
  for (int n = 0; n < 500; ++n) {
    const Joints q = RandomJoints(*robot, &engine);
    ik->SolveAll(robot->ForwardKinematics(q), &solutions);
    const std::vector<IkSolution> distinct = Distinct(solutions);
    EXPECT_EQ(solutions.count, 2 * static_cast<int>(distinct.size())) << "pose " << n;
    bool found_exact = false;
    for (int s = 0; s < solutions.count; ++s) {
      const Joints& a = solutions.solutions[s].q;
      found_exact |= (a - q).cwiseAbs().maxCoeff() < 1e-7;  // q itself, not only modulo 2π
      int copies = 0;
      for (int t = 0; t < solutions.count; ++t) {
        const Joints d = solutions.solutions[t].q - a;
        copies +=
            d.head<5>().cwiseAbs().maxCoeff() < 1e-9 && std::abs(std::abs(d[5]) - 2 * kPi) < 1e-9;
      }
      EXPECT_EQ(copies, 1) << "pose " << n << " solution " << s;
    }
    EXPECT_TRUE(found_exact) << "pose " << n;
  }
}

// A closed smooth joint path (away from the singularities) followed by SolveNearest from the
// previous solution: it stays on the path, without a jump.
TEST(IkFamiliesTest, ThreeParallelSolveNearestFollowsAPath) {
  for (const RobotSpec& spec : {testing::Ur5eDhSpec(), Ur5eRewritten()}) {
    auto robot = LoadSpec(spec);
    ASSERT_TRUE(robot);
    const std::unique_ptr<IkSolver> ik = MakeIkSolver(*robot);
    ASSERT_EQ(ik->family(), IkFamily::kThreeParallel);
    const Joints centre = (Joints() << 0.2, -1.2, 1.3, -0.6, 1.1, 0.4).finished();
    const Joints amplitude = (Joints() << 2.5, 0.3, 0.4, 3.0, 0.4, 2.5).finished();
    const int steps = 20000;
    IkSolution solution;
    solution.q = centre;
    double max_deviation = 0, max_step = 0;
    int failures = 0;
    for (int n = 1; n <= steps; ++n) {
      const double t = 2 * kPi * n / steps;
      Joints q;
      for (int i = 0; i < kDof; ++i) q[i] = centre[i] + amplitude[i] * std::sin(t + i);
      q -= amplitude.cwiseProduct((Joints() << 0, 1, 2, 3, 4, 5).finished().array().sin().matrix());
      const Joints previous = solution.q;
      if (!ik->SolveNearest(robot->ForwardKinematics(q), previous, &solution)) {
        ++failures;
        continue;
      }
      max_deviation = std::max(max_deviation, (solution.q - q).cwiseAbs().maxCoeff());
      max_step = std::max(max_step, (solution.q - previous).cwiseAbs().maxCoeff());
    }
    EXPECT_EQ(failures, 0) << spec.name;
    EXPECT_LT(max_deviation, 1e-8) << spec.name;
    EXPECT_LT(max_step, 0.01) << spec.name;
  }
}

// At the wrist singularity (q5 = 0 for the UR: axis 6 ∥ axis 4) q4 is kept from the
// reference and the pose is still reached.
TEST(IkFamiliesTest, ThreeParallelWristSingularityKeepsQ4) {
  auto robot = LoadSpec(testing::Ur5eDhSpec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik = MakeIkSolver(*robot);
  const Joints q = (Joints() << 0.4, -1.0, 1.2, 0.7, 0.0, -0.5).finished();
  const Isometry3 X = robot->ForwardKinematics(q);
  IkSolution solution;
  ASSERT_TRUE(ik->SolveNearest(X, q, &solution));
  EXPECT_LT((solution.q - q).cwiseAbs().maxCoeff(), 1e-9) << solution.q.transpose();
  Joints reference = q;
  reference[3] = 1.5;  // another q4: q6 takes the difference
  ASSERT_TRUE(ik->SolveNearest(X, reference, &solution));
  EXPECT_NEAR(solution.q[3], 1.5, 1e-9);
  EXPECT_LT(PositionError(robot->ForwardKinematics(solution.q), X), 1e-9);
  EXPECT_LT(AngleError(robot->ForwardKinematics(solution.q), X), 1e-9);
  IkSolutions solutions;
  ik->SolveAll(X, &solutions);
  ASSERT_GT(solutions.count, 0);
  for (int s = 0; s < solutions.count; ++s) {
    const Joints& a = solutions.solutions[s].q;
    EXPECT_LT(PositionError(robot->ForwardKinematics(a), X), 1e-9);
    EXPECT_LT(AngleError(robot->ForwardKinematics(a), X), 1e-9);
  }
}

// The numeric solver forced on arms that have an analytic solver: its solution sets modulo
// 2π contain every analytic branch.
void ExpectNumericFindsEveryBranch(const RobotSpec& spec, int count, uint32_t seed) {
  auto robot = LoadSpec(spec);
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> analytic = MakeIkSolver(*robot);
  ASSERT_TRUE(analytic->analytic());
  const std::unique_ptr<IkSolver> numeric = MakeNumericIkSolver(*robot);
  std::mt19937 engine(seed);
  IkSolutions expected, found;
  int branches = 0, missed = 0, missed_far = 0, extra = 0;
  for (int n = 0; n < count; ++n) {
    const Joints q = RandomJoints(*robot, &engine);
    const Isometry3 X = robot->ForwardKinematics(q);
    analytic->SolveAll(X, &expected);
    numeric->SolveAll(X, &found);
    const std::vector<IkSolution> want = Distinct(expected, 1e-5);
    const std::vector<IkSolution> got = Distinct(found, 1e-5);
    for (const IkSolution& w : want) {
      ++branches;
      bool hit = false;
      for (const IkSolution& g : got) hit |= WrappedDistance(w.q, g.q) < 1e-5;
      if (!hit) {
        ++missed;
        if (SigmaMin(*robot, w.q) > 1e-3) ++missed_far;
      }
    }
    extra += std::max(0, static_cast<int>(got.size()) - static_cast<int>(want.size()));
    for (int s = 0; s < found.count; ++s) {
      const Isometry3 X_s = robot->ForwardKinematics(found.solutions[s].q);
      ASSERT_LT(PositionError(X_s, X), 1e-9);
      ASSERT_LT(AngleError(X_s, X), 1e-9);
      ASSERT_TRUE(robot->WithinLimits(found.solutions[s].q));
      ASSERT_EQ(found.solutions[s].configuration, Configuration{});
    }
  }
  std::printf(
      "[ stats    ] numeric on %s: %d of %d branches missed (%d far from singularities), "
      "%d extra\n",
      spec.name.c_str(), missed, branches, missed_far, extra);
  EXPECT_EQ(missed_far, 0) << spec.name;
  EXPECT_EQ(extra, 0) << spec.name;
  EXPECT_LE(missed, branches / 1000) << spec.name;
}

TEST(IkFamiliesTest, NumericFindsEveryThreeParallelBranch) {
  ExpectNumericFindsEveryBranch(testing::Ur5eDhSpec(), 1500, 91);
}

TEST(IkFamiliesTest, NumericFindsEveryOpwBranch) {
  ExpectNumericFindsEveryBranch(testing::Kr6Spec(), 1500, 92);
}

// On an arm in neither family: the numeric SolveAll returns the 2π copies and every solution
// a brute force (Levenberg–Marquardt from 3000 random seeds) finds.
TEST(IkFamiliesTest, NumericOnAnArmInNoFamilyReturnsCopiesAndEveryBranch) {
  RobotSpec spec = TiltedUr5e();
  for (int i = 0; i < 5; ++i) {
    spec.joints[i].lower = -3.1;
    spec.joints[i].upper = 3.1;
  }
  auto robot = LoadSpec(spec);
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik = MakeIkSolver(*robot);
  ASSERT_EQ(ik->family(), IkFamily::kNumeric);
  std::mt19937 engine(93);
  IkSolutions solutions;
  int brute_total = 0, missed = 0;
  for (int n = 0; n < 20; ++n) {
    const Joints q = RandomJoints(*robot, &engine);
    const Isometry3 X = robot->ForwardKinematics(q);
    ik->SolveAll(X, &solutions);
    const std::vector<IkSolution> got = Distinct(solutions);
    EXPECT_EQ(solutions.count, 2 * static_cast<int>(got.size())) << "pose " << n;
    bool found_q = false;
    for (int s = 0; s < solutions.count; ++s) {
      found_q |= (solutions.solutions[s].q - q).cwiseAbs().maxCoeff() < 1e-7;
    }
    EXPECT_TRUE(found_q) << "pose " << n;
    std::vector<Joints> brute;
    for (int seed = 0; seed < 3000; ++seed) {
      const Joints start = RandomJoints(*robot, &engine);
      IkSolution solution;
      if (!ik->SolveNearest(X, start, &solution)) continue;
      bool seen = false;
      for (const Joints& b : brute) seen |= WrappedDistance(b, solution.q) < 1e-6;
      if (!seen) brute.push_back(solution.q);
    }
    brute_total += static_cast<int>(brute.size());
    for (const Joints& b : brute) {
      bool hit = false;
      for (const IkSolution& g : got) hit |= WrappedDistance(b, g.q) < 1e-6;
      missed += hit ? 0 : 1;
    }
  }
  std::printf("[ stats    ] numeric on the tilted UR5e: %d of %d brute-force solutions missed\n",
              missed, brute_total);
  EXPECT_EQ(missed, 0);
  EXPECT_GT(brute_total, 20 * 4);
}

}  // namespace
}  // namespace cellpath::core
