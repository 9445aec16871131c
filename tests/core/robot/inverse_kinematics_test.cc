#include "core/robot/ik_solver.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/SVD>
#include "core/geometry/pose.h"
#include "tests/core/robot/test_robots.h"

namespace cellpath::core {
namespace {

using testing::AngleError;
using testing::Deg;
using testing::kPi;
using testing::LoadSpec;
using testing::PositionError;
using testing::RandomJoints;
using testing::RobotSpec;

std::unique_ptr<RobotModel> LoadIrb() {
  if (!std::filesystem::exists(testing::IrbPath())) return nullptr;
  absl::StatusOr<RobotModel> robot = RobotModel::FromUrdfFile(testing::IrbPath());
  EXPECT_TRUE(robot.ok()) << robot.status();
  if (!robot.ok()) return nullptr;
  return std::make_unique<RobotModel>(*std::move(robot));
}

std::string ToString(const Joints& q) {
  std::string out;
  for (int i = 0; i < kDof; ++i) out += std::to_string(q[i]) + " ";
  return out;
}

double MinSingularValue(const RobotModel& robot, const Joints& q) {
  const Jacobian J = robot.TcpJacobian(q, Isometry3::Identity());
  return Eigen::JacobiSVD<Jacobian>(J).singularValues()(kDof - 1);
}

TEST(InverseKinematicsTest, RecognizesOpwArms) {
  auto kr6 = LoadSpec(testing::Kr6Spec());
  auto rotated = LoadSpec(testing::RotatedKr6Spec());
  ASSERT_TRUE(kr6 && rotated);
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*kr6);
  const IkSolver& ik = *ik_owner;
  EXPECT_TRUE(ik.analytic()) << ik.reason();
  EXPECT_EQ(ik.family(), IkFamily::kOpw);
  const std::unique_ptr<IkSolver> ik_rotated_owner = MakeIkSolver(*rotated);
  const IkSolver& ik_rotated = *ik_rotated_owner;
  EXPECT_TRUE(ik_rotated.analytic()) << ik_rotated.reason();
  auto irb = LoadIrb();
  if (irb) {
    const std::unique_ptr<IkSolver> ik_irb_owner = MakeIkSolver(*irb);
    const IkSolver& ik_irb = *ik_irb_owner;
    EXPECT_TRUE(ik_irb.analytic()) << ik_irb.reason();
  }
}

TEST(InverseKinematicsTest, Ur5IsThreeParallel) {
  auto ur5 = LoadSpec(testing::Ur5Spec());
  ASSERT_TRUE(ur5);
  const std::unique_ptr<IkSolver> ik = MakeIkSolver(*ur5);
  EXPECT_EQ(ik->family(), IkFamily::kThreeParallel) << ik->reason();
  EXPECT_TRUE(ik->analytic());
  EXPECT_TRUE(ik->has_configurations());
}

TEST(InverseKinematicsTest, ReportsNonParallelElbowAxis) {
  RobotSpec spec = testing::Kr6Spec();
  spec.joints[2].axis = {0, 1, 1e-6};  // axis 3 tilted by 1 µrad: beyond the 1e-9 tolerance
  auto robot = LoadSpec(spec);
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  EXPECT_FALSE(ik.analytic());
  EXPECT_NE(ik.reason().find("axes 2 and 3 are not parallel"), std::string::npos) << ik.reason();
}

struct RoundTripStats {
  double max_position_error = 0;
  double max_angle_error = 0;
  double max_recovery_error = 0;  // over the poses where the original q was recovered
  int missed = 0;                 // original q not among the solutions (near singular)
  int solutions = 0;
};

// Random q within limits → FK → SolveAll: every solution reproduces the pose within 1e-9
// and the limits, and the original q is among them (to 1e-7) with the same configuration
// flags, unless the arm is near a singularity.
RoundTripStats RoundTrip(const RobotModel& robot, int count, uint32_t seed) {
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(robot);
  const IkSolver& ik = *ik_owner;
  EXPECT_TRUE(ik.analytic()) << ik.reason();
  std::mt19937 engine(seed);
  RoundTripStats stats;
  IkSolutions solutions;
  for (int n = 0; n < count; ++n) {
    const Joints q = RandomJoints(robot, &engine);
    const Isometry3 X = robot.ForwardKinematics(q);
    ik.SolveAll(X, &solutions);
    EXPECT_GT(solutions.count, 0) << q.transpose();
    stats.solutions += solutions.count;
    double nearest = std::numeric_limits<double>::infinity();
    int nearest_index = -1;
    for (int s = 0; s < solutions.count; ++s) {
      const IkSolution& solution = solutions.solutions[s];
      EXPECT_TRUE(robot.WithinLimits(solution.q)) << solution.q.transpose();
      const Isometry3 Xs = robot.ForwardKinematics(solution.q);
      stats.max_position_error = std::max(stats.max_position_error, PositionError(Xs, X));
      stats.max_angle_error = std::max(stats.max_angle_error, AngleError(Xs, X));
      const double distance = (solution.q - q).cwiseAbs().maxCoeff();
      if (distance < nearest) {
        nearest = distance;
        nearest_index = s;
      }
      if (MinSingularValue(robot, solution.q) > 1e-6) {
        EXPECT_EQ(ik.ConfigurationOf(solution.q), solution.configuration) << solution.q.transpose();
      }
    }
    if (nearest <= 1e-7) {
      stats.max_recovery_error = std::max(stats.max_recovery_error, nearest);
      const Configuration expected = ik.ConfigurationOf(q);
      EXPECT_EQ(solutions.solutions[nearest_index].configuration, expected) << q.transpose();
    } else {
      ++stats.missed;
      EXPECT_LT(MinSingularValue(robot, q), 1e-3)
          << "original q missed away from a singularity: " << q.transpose() << " nearest "
          << nearest;
    }
  }
  EXPECT_LT(stats.max_position_error, 1e-9);
  EXPECT_LT(stats.max_angle_error, 1e-9);
  EXPECT_LT(stats.missed, count / 1000 + 1);
  std::printf(
      "[ stats    ] %s: %d poses, %d solutions, max |Δp| %.3g m, max angle %.3g rad, "
      "max |q − q_original| %.3g rad, %d missed near singularities\n",
      robot.name().c_str(), count, stats.solutions, stats.max_position_error, stats.max_angle_error,
      stats.max_recovery_error, stats.missed);
  return stats;
}

TEST(InverseKinematicsTest, ForwardThenInverseRecoversPoseKr6) {
  auto robot = LoadSpec(testing::Kr6Spec());
  ASSERT_TRUE(robot);
  RoundTrip(*robot, 100000, 1);
}

TEST(InverseKinematicsTest, ForwardThenInverseRecoversPoseRotatedBaseAndFlange) {
  auto robot = LoadSpec(testing::RotatedKr6Spec());
  ASSERT_TRUE(robot);
  RoundTrip(*robot, 20000, 2);
}

TEST(InverseKinematicsTest, ForwardThenInverseRecoversPoseWithAxis3Flipped) {
  // Axis 3 against axis 2 (and axis 5 flipped): step 2→3 is Rz(φ0)·Rx(π) internally.
  RobotSpec spec = testing::Kr6Spec();
  spec.joints[2].axis = {0, -1, 0};
  std::swap(spec.joints[2].lower, spec.joints[2].upper);
  spec.joints[2].lower = -spec.joints[2].lower;
  spec.joints[2].upper = -spec.joints[2].upper;
  spec.joints[4].axis = {0, -1, 0};
  auto robot = LoadSpec(spec);
  ASSERT_TRUE(robot);
  RoundTrip(*robot, 20000, 4);
}

TEST(InverseKinematicsTest, ForwardThenInverseRecoversPoseIrb2400) {
  auto robot = LoadIrb();
  if (!robot) GTEST_SKIP() << "fixture absent: " << testing::IrbPath();
  RoundTrip(*robot, 100000, 3);
}

TEST(InverseKinematicsTest, SolveAllReturnsEightBranchesWithTwoPiCopies) {
  auto robot = LoadIrb();
  if (!robot) GTEST_SKIP() << "fixture absent: " << testing::IrbPath();
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  // A pose whose q6 = 0.5 has copies 0.5 ± 2π inside ±6.9813.
  const Joints q = (Joints() << 0.2, 0.3, -0.2, 0.4, 0.6, 0.5).finished();
  IkSolutions solutions;
  ik.SolveAll(robot->ForwardKinematics(q), &solutions);
  int copies_of_original = 0;
  for (int s = 0; s < solutions.count; ++s) {
    const Joints& qs = solutions.solutions[s].q;
    Joints d = qs - q;
    d[5] = std::remainder(d[5], 2 * kPi);
    if (d.cwiseAbs().maxCoeff() < 1e-9) ++copies_of_original;
  }
  EXPECT_EQ(copies_of_original, 3);  // q6 = 0.5, 0.5 + 2π, 0.5 − 2π
}

TEST(InverseKinematicsTest, WristSingularityKeepsQ4AtZero) {
  auto robot = LoadSpec(testing::Kr6Spec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  const Joints q = (Joints() << 0.3, -0.8, 0.6, 0.7, 0.0, -0.4).finished();
  const Isometry3 X = robot->ForwardKinematics(q);
  IkSolutions solutions;
  ik.SolveAll(X, &solutions);
  ASSERT_GT(solutions.count, 0);
  bool found_sum = false;
  for (int s = 0; s < solutions.count; ++s) {
    const Joints& qs = solutions.solutions[s].q;
    EXPECT_TRUE(qs.allFinite());
    EXPECT_LT(PositionError(robot->ForwardKinematics(qs), X), 1e-9);
    EXPECT_LT(AngleError(robot->ForwardKinematics(qs), X), 1e-9);
    if (std::abs(qs[4]) < 1e-9) {
      EXPECT_EQ(qs[3], 0.0);  // q4 = 0, q6 carries q4 + q6 (both axes −x)
      if (std::abs(std::remainder(qs[5] - (q[3] + q[5]), 2 * kPi)) < 1e-9) found_sum = true;
    }
  }
  EXPECT_TRUE(found_sum);
}

TEST(InverseKinematicsTest, StretchedElbowHasNoNan) {
  auto robot = LoadSpec(testing::Kr6Spec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  // Forearm (0.42, 0.035) turned onto the upper arm's line: q3 = atan2(0.035, 0.42).
  const Joints q = (Joints() << 0.3, -0.5, std::atan2(0.035, 0.42), 0.4, 0.7, -0.2).finished();
  const Isometry3 X = robot->ForwardKinematics(q);
  IkSolutions solutions;
  ik.SolveAll(X, &solutions);
  ASSERT_GT(solutions.count, 0);
  double nearest = 1e9;
  for (int s = 0; s < solutions.count; ++s) {
    const Joints& qs = solutions.solutions[s].q;
    ASSERT_TRUE(qs.allFinite());
    EXPECT_LT(PositionError(robot->ForwardKinematics(qs), X), 1e-9);
    EXPECT_LT(AngleError(robot->ForwardKinematics(qs), X), 1e-9);
    nearest = std::min(nearest, (qs - q).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(nearest, 1e-6);
}

TEST(InverseKinematicsTest, WristCentreOnAxisOneKeepsQ1) {
  auto robot = LoadIrb();
  if (!robot) GTEST_SKIP() << "fixture absent: " << testing::IrbPath();
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  // The IRB 2400's wrist centre is the origin of the frame after joint 5; with q1 = 0 it
  // stays in the xz plane (b = 0). Bisect q2 until it lies on axis 1 (x = 0).
  Joints q = (Joints() << 0.0, 0.0, 0.5, 0.3, 0.6, -0.4).finished();
  const auto wrist_x = [&](double q2) {
    Joints p = q;
    p[1] = q2;
    std::array<Isometry3, kDof> frames;
    robot->JointFrames(p, &frames);
    return frames[4].translation().x();
  };
  double lo = -1.7, hi = 0.0;
  ASSERT_LT(wrist_x(lo) * wrist_x(hi), 0.0);
  for (int n = 0; n < 200; ++n) {
    const double mid = 0.5 * (lo + hi);
    (wrist_x(mid) * wrist_x(lo) > 0 ? lo : hi) = mid;
  }
  q[1] = 0.5 * (lo + hi);
  ASSERT_LT(std::abs(wrist_x(q[1])), 1e-14);
  const Isometry3 X = robot->ForwardKinematics(q);
  IkSolutions solutions;
  ik.SolveAll(X, &solutions);
  ASSERT_GT(solutions.count, 0);
  for (int s = 0; s < solutions.count; ++s) {
    const Joints& qs = solutions.solutions[s].q;
    ASSERT_TRUE(qs.allFinite());
    EXPECT_LT(PositionError(robot->ForwardKinematics(qs), X), 1e-9);
    EXPECT_LT(AngleError(robot->ForwardKinematics(qs), X), 1e-9);
  }
  // q1 is free here: SolveNearest keeps q_previous's q1 and still meets the pose.
  Joints previous = q;
  previous[0] = 0.7;
  IkSolution solution;
  ASSERT_TRUE(ik.SolveNearest(X, previous, &solution));
  EXPECT_LT(PositionError(robot->ForwardKinematics(solution.q), X), 1e-9);
  EXPECT_LT(AngleError(robot->ForwardKinematics(solution.q), X), 1e-9);
  EXPECT_NEAR(solution.q[0], 0.7, 1e-9);
}

TEST(InverseKinematicsTest, UnreachablePoseHasNoSolution) {
  auto robot = LoadSpec(testing::Kr6Spec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  Isometry3 X = robot->ForwardKinematics(Joints::Zero());
  X.translation() = Vector3(3.0, 0.5, 0.4);
  IkSolutions solutions;
  ik.SolveAll(X, &solutions);
  EXPECT_EQ(solutions.count, 0);
  IkSolution solution;
  solution.q = Joints::Constant(7.0);
  EXPECT_FALSE(ik.SolveNearest(X, Joints::Zero(), &solution));
  EXPECT_EQ(solution.q, Joints::Constant(7.0));  // untouched
  // Inside the cylinder |(X, Y)| < |b| around axis 1 is impossible only with b ≠ 0; a pose
  // straight below the base is out of reach for the KR6 (shoulder 0.4 m up, reach 0.9 m).
  X.translation() = Vector3(0, 0, -1.2);
  ik.SolveAll(X, &solutions);
  EXPECT_EQ(solutions.count, 0);
}

// Follows a densely sampled joint path with SolveNearest from its first sample; returns the
// largest deviation from the path over samples where `exact(i)` holds, and checks continuity.
struct PathResult {
  double max_deviation = 0;
  double max_jump = 0;
  double max_path_step = 0;
  bool all_solved = true;
  std::string first_deviation;  // the first sample off the path by more than 1e-7, if any
};

PathResult FollowPath(const RobotModel& robot, const IkSolver& ik, const std::vector<Joints>& path,
                      bool use_seed, const std::function<bool(int)>& exact) {
  PathResult result;
  Joints previous = path.front();
  Joints previous_velocity = Joints::Zero();
  for (size_t i = 1; i < path.size(); ++i) {
    const Isometry3 X = robot.ForwardKinematics(path[i]);
    IkSolution solution;
    const Joints seed = use_seed ? Joints(previous + previous_velocity) : previous;
    if (!ik.SolveNearest(X, previous, seed, &solution)) {
      result.all_solved = false;
      ADD_FAILURE() << "no solution at sample " << i;
      break;
    }
    EXPECT_TRUE(robot.WithinLimits(solution.q));
    EXPECT_LT(PositionError(robot.ForwardKinematics(solution.q), X), 1e-9) << i;
    EXPECT_LT(AngleError(robot.ForwardKinematics(solution.q), X), 1e-9) << i;
    if (exact(static_cast<int>(i))) {
      if ((solution.q - path[i]).cwiseAbs().maxCoeff() > 1e-7 && result.first_deviation.empty()) {
        result.first_deviation = "sample " + std::to_string(i) + ": previous " +
                                 ToString(previous) + "path " + ToString(path[i]) + "solution " +
                                 ToString(solution.q);
      }
      result.max_deviation =
          std::max(result.max_deviation, (solution.q - path[i]).cwiseAbs().maxCoeff());
    }
    result.max_jump = std::max(result.max_jump, (solution.q - previous).cwiseAbs().maxCoeff());
    result.max_path_step =
        std::max(result.max_path_step, (path[i] - path[i - 1]).cwiseAbs().maxCoeff());
    previous_velocity = solution.q - previous;
    previous = solution.q;
  }
  return result;
}

// A smooth random path: q(t) = centre + Σ amplitude·sin(ω t + φ), kept inside the limits.
std::vector<Joints> SmoothPath(const RobotModel& robot, int samples, uint32_t seed) {
  std::mt19937 engine(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Joints centre, amplitude[3], omega[3], phase[3];
  for (int i = 0; i < kDof; ++i) {
    const JointLimits& l = robot.joints()[i].limits;
    const double range = std::min(l.upper - l.lower, 2 * kPi);
    centre[i] = 0.5 * (l.lower + l.upper) + 0.2 * range * (unit(engine) - 0.5);
    for (int k = 0; k < 3; ++k) {
      amplitude[k][i] = 0.1 * range * unit(engine);
      omega[k][i] = 1.0 + 3.0 * unit(engine);
      phase[k][i] = 2 * kPi * unit(engine);
    }
  }
  std::vector<Joints> path;
  for (int n = 0; n < samples; ++n) {
    const double t = 2 * kPi * n / (samples - 1);
    Joints q = centre;
    for (int k = 0; k < 3; ++k) {
      q += (amplitude[k].array() * (omega[k].array() * t + phase[k].array()).sin()).matrix();
    }
    path.push_back(q);
  }
  return path;
}

// A smooth path that stays in one shoulder/elbow configuration (crossing the stretched elbow
// or axis 1 is ambiguous for a nearest-to-previous rule: the mirrored branch is as close).
std::vector<Joints> SmoothPathInOneArmConfiguration(const RobotModel& robot, const IkSolver& ik,
                                                    int samples, uint32_t* seed) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::vector<Joints> path = SmoothPath(robot, samples, (*seed)++);
    const Configuration first = ik.ConfigurationOf(path.front());
    bool same = true;
    for (const Joints& q : path) {
      const Configuration c = ik.ConfigurationOf(q);
      same = same && c.shoulder == first.shoulder && c.elbow == first.elbow;
    }
    if (same) return path;
  }
  ADD_FAILURE() << "no single-configuration path found";
  return SmoothPath(robot, samples, *seed);
}

TEST(InverseKinematicsTest, SolveNearestFollowsSmoothPath) {
  std::vector<std::unique_ptr<RobotModel>> robots;
  robots.push_back(LoadSpec(testing::Kr6Spec()));
  robots.push_back(LoadSpec(testing::RotatedKr6Spec()));
  robots.push_back(LoadIrb());
  uint32_t seed = 40;
  for (const auto& robot : robots) {
    if (!robot) continue;
    const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
    const IkSolver& ik = *ik_owner;
    for (int trial = 0; trial < 5; ++trial) {
      const std::vector<Joints> path = SmoothPathInOneArmConfiguration(*robot, ik, 20000, &seed);
      const PathResult result = FollowPath(*robot, ik, path, false, [](int) { return true; });
      EXPECT_TRUE(result.all_solved);
      EXPECT_LT(result.max_deviation, 1e-7)
          << robot->name() << " trial " << trial << " " << result.first_deviation;
      EXPECT_LT(result.max_jump, result.max_path_step + 1e-7) << robot->name();
    }
  }
}

TEST(InverseKinematicsTest, SolveNearestPassesWristSingularityContinuously) {
  auto robot = LoadSpec(testing::Kr6Spec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  // q5 crosses 0 linearly and hits it exactly at sample 1000; q4 and q6 keep turning.
  std::vector<Joints> path;
  for (int n = 0; n <= 2000; ++n) {
    const double t = (n - 1000) / 1000.0;
    path.push_back((Joints() << 0.4 + 0.2 * t, -0.9 + 0.1 * t, 0.8 - 0.1 * t, 0.6 + 0.5 * t,
                    0.3 * t, -0.7 + 0.8 * t)
                       .finished());
  }
  EXPECT_EQ(path[1000][4], 0.0);
  const PathResult result =
      FollowPath(*robot, ik, path, false, [&](int i) { return std::abs(path[i][4]) > 1e-6; });
  EXPECT_TRUE(result.all_solved);
  EXPECT_LT(result.max_deviation, 1e-7);
  // At the singular sample q4 stays at its previous value and q6 takes the step: the joints
  // stay continuous (no π flip of q4 and q6).
  EXPECT_LT(result.max_jump, 2 * result.max_path_step + 1e-9);
}

TEST(InverseKinematicsTest, SolveNearestCrossesPiOnWideJointWithoutJump) {
  std::vector<std::unique_ptr<RobotModel>> robots;
  robots.push_back(LoadSpec(testing::Kr6Spec()));
  robots.push_back(LoadIrb());
  for (const auto& robot : robots) {
    if (!robot) continue;
    const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
    const IkSolver& ik = *ik_owner;
    std::vector<Joints> path;
    for (int n = 0; n <= 3000; ++n) {
      const double t = n / 3000.0;
      // q6 from 2.6 to 4.2 rad (through π, inside ±350° / ±6.98), q4 from −2.6 to −3.2 (through
      // −π, inside the IRB's ±3.49 and the KR6's ±185° = ±3.229).
      path.push_back((Joints() << -0.5 + 0.3 * t, 0.2 - 0.3 * t, -0.3 + 0.2 * t, -2.6 - 0.6 * t,
                      0.8 - 0.3 * t, 2.6 + 1.6 * t)
                         .finished());
    }
    const PathResult result = FollowPath(*robot, ik, path, false, [](int) { return true; });
    EXPECT_TRUE(result.all_solved) << robot->name();
    EXPECT_LT(result.max_deviation, 1e-7) << robot->name() << " " << result.first_deviation;
    EXPECT_LT(result.max_jump, result.max_path_step + 1e-7) << robot->name();
  }
}

TEST(InverseKinematicsTest, ContinuousJointWindsAndHasFourCopies) {
  RobotSpec spec = testing::Kr6Spec();
  spec.joints[5].type = "continuous";
  auto robot = LoadSpec(spec);
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  ASSERT_TRUE(ik.analytic());
  // Winding q6 through 2.25 turns (from −2 to 12.14 rad, inside ±4π) follows without a jump.
  std::vector<Joints> path;
  for (int n = 0; n <= 4000; ++n) {
    const double t = n / 4000.0;
    path.push_back((Joints() << 0.1, -0.7, 0.5, 0.3, 0.9, -2.0 + 4.5 * kPi * t).finished());
  }
  const PathResult result = FollowPath(*robot, ik, path, false, [](int) { return true; });
  EXPECT_TRUE(result.all_solved);
  EXPECT_LT(result.max_deviation, 1e-7);
  // SolveAll: q6 has 4 copies within ±4π for each branch.
  IkSolutions solutions;
  const Joints q = path.back();
  ik.SolveAll(robot->ForwardKinematics(q), &solutions);
  int copies = 0;
  for (int s = 0; s < solutions.count; ++s) {
    Joints d = solutions.solutions[s].q - q;
    const double turns = d[5] / (2 * kPi);
    d[5] -= 2 * kPi * std::round(turns);
    if (d.cwiseAbs().maxCoeff() < 1e-9) ++copies;
    EXPECT_LE(std::abs(solutions.solutions[s].q[5]), 4 * kPi);
  }
  EXPECT_EQ(copies, 4);
}

// SolveAll must list, for every branch, every combination of the 2π copies inside the limits
// (capacity permitting) and nothing else: checked against a brute force on 300 random q.
// With zero_q6_in_odd_trials, every other q has q6 = 0, whose copies reach both limits of a
// ±4π axis 6: five copies.
void ExpectEveryCopyOfEveryBranch(const RobotSpec& spec, unsigned seed,
                                  bool zero_q6_in_odd_trials = false) {
  auto robot = LoadSpec(spec);
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  ASSERT_TRUE(ik.analytic());
  std::mt19937 engine(seed);
  const auto& joints = robot->joints();
  int checked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Joints q = testing::RandomJoints(*robot, &engine);
    if (zero_q6_in_odd_trials && trial % 2 == 1) q[5] = 0;
    IkSolutions solutions;
    ik.SolveAll(robot->ForwardKinematics(q), &solutions);
    // The branch of q: solutions equal to q up to 2π on every joint.
    int same_branch = 0;
    for (int s = 0; s < solutions.count; ++s) {
      const Joints& x = solutions.solutions[s].q;
      for (int i = 0; i < kDof; ++i) {
        EXPECT_GE(x[i], joints[i].limits.lower);
        EXPECT_LE(x[i], joints[i].limits.upper);
      }
      Joints d = x - q;
      for (int i = 0; i < kDof; ++i) d[i] -= 2 * kPi * std::round(d[i] / (2 * kPi));
      if (d.cwiseAbs().maxCoeff() < 1e-9) ++same_branch;
      for (int r = 0; r < s; ++r) {
        EXPECT_GT((solutions.solutions[r].q - x).cwiseAbs().maxCoeff(), 1e-6) << "duplicate";
      }
    }
    // Brute force: the copies of each joint of q inside its limits.
    int expected = 1;
    for (int i = 0; i < kDof; ++i) {
      int copies = 0;
      for (int k = -8; k <= 8; ++k) {
        const double x = q[i] + 2 * kPi * k;
        copies += x >= joints[i].limits.lower && x <= joints[i].limits.upper ? 1 : 0;
      }
      expected *= copies;
    }
    if (solutions.count == IkSolutions::kCapacity) {
      EXPECT_GE(same_branch, 1);  // overflow keeps each branch's primary copy
      continue;
    }
    EXPECT_EQ(same_branch, expected) << "trial " << trial;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(InverseKinematicsTest, SolveAllListsEveryCopyOfSeveralWideJoints) {
  // Axes 1, 4 and 6 span 1.4, 2.2 and 3.1 turns.
  RobotSpec spec = testing::Kr6Spec();
  spec.joints[0].lower = -1.4 * kPi, spec.joints[0].upper = 1.4 * kPi;
  spec.joints[3].lower = -2.2 * kPi, spec.joints[3].upper = 2.2 * kPi;
  spec.joints[5].lower = -3.1 * kPi, spec.joints[5].upper = 3.1 * kPi;
  ExpectEveryCopyOfEveryBranch(spec, 61);
}

TEST(InverseKinematicsTest, SolveAllListsEveryCopyOfAJointOfFourTurns) {
  // Axis 6 spans ±4π, the widest a URDF may give: 4 copies, and 5 for q6 = 0 (more than the
  // emission's table holds), beside axis 1's 1.1 turns (a second copy for |q1| > 0.9π).
  RobotSpec spec = testing::Kr6Spec();
  spec.joints[0].lower = -1.1 * kPi, spec.joints[0].upper = 1.1 * kPi;
  spec.joints[5].lower = -4 * kPi, spec.joints[5].upper = 4 * kPi;
  ExpectEveryCopyOfEveryBranch(spec, 62, true);
}

TEST(InverseKinematicsTest, NumericSolverConvergesFromNearbySeeds) {
  auto robot = LoadSpec(testing::Ur5Spec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeNumericIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  ASSERT_FALSE(ik.analytic());
  std::mt19937 engine(50);
  std::uniform_real_distribution<double> offset(-0.05, 0.05);
  int converged = 0, recovered = 0;
  const int trials = 2000;
  for (int n = 0; n < trials; ++n) {
    Joints q;
    for (int i = 0; i < kDof; ++i) q[i] = std::uniform_real_distribution<double>(-3, 3)(engine);
    const Isometry3 X = robot->ForwardKinematics(q);
    Joints seed = q;
    for (int i = 0; i < kDof; ++i) seed[i] += offset(engine);
    IkSolution solution;
    if (!ik.SolveNearest(X, seed, &solution)) continue;
    ++converged;
    ASSERT_TRUE(solution.q.allFinite());
    EXPECT_LT(PositionError(robot->ForwardKinematics(solution.q), X), 1e-12);
    EXPECT_LT(AngleError(robot->ForwardKinematics(solution.q), X), 1e-11);
    EXPECT_TRUE(robot->WithinLimits(solution.q));
    if ((solution.q - q).cwiseAbs().maxCoeff() < 1e-8) ++recovered;
  }
  std::printf("[ stats    ] numeric UR5: %d/%d converged, %d recovered the original q\n", converged,
              trials, recovered);
  EXPECT_GE(converged, trials * 99 / 100);
  EXPECT_GE(recovered, trials * 98 / 100);
}

TEST(InverseKinematicsTest, NumericSolverFollowsPath) {
  auto robot = LoadSpec(testing::Ur5Spec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeNumericIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  for (uint32_t seed : {60u, 61u}) {
    const std::vector<Joints> path = SmoothPath(*robot, 5000, seed);
    const PathResult result = FollowPath(*robot, ik, path, true, [](int) { return true; });
    EXPECT_TRUE(result.all_solved);
    EXPECT_LT(result.max_deviation, 1e-7);
  }
}

TEST(InverseKinematicsTest, NumericSolverReportsUnreachable) {
  auto robot = LoadSpec(testing::Ur5Spec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeNumericIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  Isometry3 X = robot->ForwardKinematics(Joints::Constant(0.3));
  X.translation() = Vector3(2.5, 1.0, 0.3);
  IkSolution solution;
  solution.q = Joints::Constant(9.0);
  EXPECT_FALSE(ik.SolveNearest(X, Joints::Constant(0.3), &solution));
  EXPECT_EQ(solution.q, Joints::Constant(9.0));
  IkSolutions solutions;
  ik.SolveAll(X, &solutions);
  EXPECT_EQ(solutions.count, 0);
}

TEST(InverseKinematicsTest, NumericSolveAllFindsDistinctSolutions) {
  auto robot = LoadSpec(testing::Ur5Spec());
  ASSERT_TRUE(robot);
  const std::unique_ptr<IkSolver> ik_owner = MakeNumericIkSolver(*robot);
  const IkSolver& ik = *ik_owner;
  std::mt19937 engine(70);
  int found_original = 0;
  const int trials = 20;
  for (int n = 0; n < trials; ++n) {
    Joints q;
    for (int i = 0; i < kDof; ++i) q[i] = std::uniform_real_distribution<double>(-3, 3)(engine);
    const Isometry3 X = robot->ForwardKinematics(q);
    IkSolutions solutions;
    ik.SolveAll(X, &solutions);
    ASSERT_GT(solutions.count, 0);
    int distinct = 0;  // modulo 2π: a 6R arm has at most 16, the UR geometry 8
    for (int s = 0; s < solutions.count; ++s) {
      bool copy = false;
      for (int t = 0; t < s && !copy; ++t) {
        Joints d = solutions.solutions[t].q - solutions.solutions[s].q;
        for (int i = 0; i < kDof; ++i) d[i] = std::remainder(d[i], 2 * kPi);
        copy = d.cwiseAbs().maxCoeff() < 1e-6;
      }
      distinct += copy ? 0 : 1;
    }
    EXPECT_LE(distinct, 8);
    bool found = false;
    for (int s = 0; s < solutions.count; ++s) {
      const Joints& qs = solutions.solutions[s].q;
      EXPECT_LT(PositionError(robot->ForwardKinematics(qs), X), 1e-10);
      EXPECT_LT(AngleError(robot->ForwardKinematics(qs), X), 1e-10);
      for (int t = 0; t < s; ++t) {
        EXPECT_GT((solutions.solutions[t].q - qs).cwiseAbs().maxCoeff(), 1e-6);
      }
      Joints d = qs - q;
      for (int i = 0; i < kDof; ++i) d[i] = std::remainder(d[i], 2 * kPi);
      found |= d.cwiseAbs().maxCoeff() < 1e-7;
    }
    found_original += found;
  }
  EXPECT_GE(found_original, trials - 1);
}

}  // namespace
}  // namespace cellpath::core
