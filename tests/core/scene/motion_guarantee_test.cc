// The motion check's guarantee on random contacts between samples: thin plates, slivers and
// grazing passes at random positions, each touched by a fast motion between two samples that
// are both clear, against a dense brute-force reference that is independent of FCL (the
// separating-axis test of two boxes at 256 states of the motion). Whatever the reference
// finds, CheckMotion must find: at least 10,000 such contacts (2,000 under the sanitizers),
// hundreds of them grazing passes that the reference sees at one or two of its states.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "tests/common/box_mesh.h"
#include "tests/common/paper_robot.h"

#include "core/robot/robot_model.h"
#include "core/scene/collision_world.h"

namespace cellpath::core {
namespace {

// A box: pose (centre and axes) and half sizes.
struct Box {
  Isometry3 X;
  Vector3 half;
};

// Whether two closed boxes overlap: the separating-axis test over the 15 axes (Gottschalk,
// Lin and Manocha; Ericson, Real-Time Collision Detection 4.4.1). A cross-product axis of
// near-parallel edges is degenerate (near zero) and separates nothing; 1e-12 keeps its
// rounding from separating boxes that touch.
bool Overlap(const Box& a, const Box& b) {
  const Matrix3 Ra = a.X.linear(), Rb = b.X.linear();
  const Matrix3 R = Ra.transpose() * Rb;  // b's axes in a's frame
  const Vector3 t = Ra.transpose() * (b.X.translation() - a.X.translation());
  Matrix3 abs_R;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) abs_R(i, j) = std::abs(R(i, j)) + 1e-12;
  }
  for (int i = 0; i < 3; ++i) {
    const double ra = a.half[i], rb = b.half.dot(abs_R.row(i));
    if (std::abs(t[i]) > ra + rb) return false;
  }
  for (int j = 0; j < 3; ++j) {
    const double ra = a.half.dot(abs_R.col(j)), rb = b.half[j];
    if (std::abs(t.dot(R.col(j))) > ra + rb) return false;
  }
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = a.half[i1] * abs_R(i2, j) + a.half[i2] * abs_R(i1, j);
      const double rb = b.half[j1] * abs_R(i, j2) + b.half[j2] * abs_R(i, j1);
      if (std::abs(t[i2] * R(i1, j) - t[i1] * R(i2, j)) > ra + rb) return false;
    }
  }
  return true;
}

Isometry3 RandomPose(std::mt19937_64& engine, const Vector3& centre, double spread) {
  std::uniform_real_distribution<double> uniform(-1, 1);
  Isometry3 X = Isometry3::Identity();
  X.linear() = Eigen::Quaterniond(Eigen::Vector4d(uniform(engine), uniform(engine), uniform(engine),
                                                  uniform(engine))
                                      .normalized())
                   .toRotationMatrix();
  X.translation() = centre + spread * Vector3(uniform(engine), uniform(engine), uniform(engine));
  return X;
}

struct Motion {
  Joints q0, q1;
};

Joints Lerp(const Motion& m, double s) { return m.q0 + s * (m.q1 - m.q0); }

class MotionGuaranteeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_ = testing::LoadPaperRobot();
    ASSERT_NE(robot_, nullptr);
  }

  // The moving box (on the last frame, X_FB from it) at q, in the world (= base) frame.
  Box MovingAt(const Joints& q, const Isometry3& X_FB, const Vector3& half) const {
    std::array<Isometry3, kDof> X_B;
    robot_->JointFrames(q, &X_B);
    return {X_B[kDof - 1] * X_FB, half};
  }

  std::unique_ptr<RobotModel> robot_;
};

// Worlds of 16 random obstacles around the tool: 1 mm plates (the moving body a 2 × 2 ×
// 120 mm sliver) or 1.5 mm rods (the moving body a 1 mm plate). In each, random fast motions
// (up to 0.12 rad per joint in 4 ms, linear in the joints) from a clear sample to a clear
// sample; those the reference sees touching anything at one of its 255 inner states are
// contacts between samples, and CheckMotion must report a contact for each.
TEST_F(MotionGuaranteeTest, EveryContactBetweenSamplesIsFound) {
  constexpr int kObstacles = 16;
  constexpr int kReferenceStates = 256;
  // 10,000 in the Release build (the guarantee's figure); a fifth under the sanitizers, which
  // run this 10× slower and are there for memory errors, not for the count.
  constexpr int kWanted = CELLPATH_SLOWDOWN > 1 ? 2000 : 10000;
  std::mt19937_64 engine(20261217);
  std::uniform_real_distribution<double> uniform(-1, 1);
  int contacts = 0, grazing = 0, trials = 0, missed = 0, worlds = 0;
  CollisionChecker* checker = nullptr;
  MotionCheckResult result;
  while (contacts < kWanted && worlds < 1000) {
    ++worlds;
    const bool sliver = worlds % 2 == 1;
    const Vector3 moving_half =
        sliver ? Vector3(0.001, 0.001, 0.060) : Vector3(0.040, 0.040, 0.0005);
    const Vector3 obstacle_half =
        sliver ? Vector3(0.050, 0.050, 0.0005) : Vector3(0.00075, 0.00075, 0.075);
    Isometry3 X_FB = Isometry3::Identity();
    X_FB.translation() = Vector3(0.0, 0.0, 0.08);  // ahead of the flange
    Joints centre;
    centre << 0.6 * uniform(engine), -1.2 + 0.3 * uniform(engine), 1.2 + 0.3 * uniform(engine),
        uniform(engine), 1.0 + 0.4 * uniform(engine), uniform(engine);
    const Vector3 tool = MovingAt(centre, X_FB, moving_half).X.translation();
    SceneDescription scene;
    BodyDescription moving;
    moving.name = "probe";
    moving.kind = BodyKind::kToolHolder;
    moving.frame = kDof - 1;
    moving.X_FB = X_FB;
    moving.mesh = testing::BoxMesh(2 * moving_half);
    scene.bodies.push_back(moving);
    std::vector<Box> obstacles;
    for (int k = 0; k < kObstacles; ++k) {
      BodyDescription body;
      body.name = "obstacle_" + std::to_string(k);
      body.kind = BodyKind::kFixture;
      body.frame = kWorldFrame;
      body.X_FB = RandomPose(engine, tool, 0.07);
      body.mesh = testing::BoxMesh(2 * obstacle_half);
      obstacles.push_back({body.X_FB, obstacle_half});
      scene.bodies.push_back(std::move(body));
    }
    auto world = CollisionWorld::Create(*robot_, scene);
    ASSERT_TRUE(world.ok()) << world.status();
    CollisionChecker world_checker(**world);
    checker = &world_checker;
    // Bounding spheres first (exact: boxes whose spheres are apart do not touch).
    const double reach = moving_half.norm() + obstacle_half.norm();
    const auto touches = [&](const Joints& q) {
      const Box probe = MovingAt(q, X_FB, moving_half);
      for (const Box& o : obstacles) {
        if ((probe.X.translation() - o.X.translation()).squaredNorm() > reach * reach) continue;
        if (Overlap(probe, o)) return true;
      }
      return false;
    };
    // States of the motion at which the reference sees a contact.
    const auto touching_states = [&](const Motion& motion) {
      int touching = 0;
      for (int k = 1; k < kReferenceStates; ++k) {
        touching += touches(Lerp(motion, static_cast<double>(k) / kReferenceStates)) ? 1 : 0;
      }
      return touching;
    };
    const auto check = [&](const Motion& motion, int touching, const char* what) {
      ++contacts;
      grazing += touching <= 2 ? 1 : 0;
      checker->CheckMotion({{0.0, motion.q0}, {0.004, motion.q1}}, nullptr, nullptr, 0.0, &result);
      const bool found =
          std::any_of(result.findings.begin(), result.findings.end(),
                      [](const MotionCheckResult::Finding& f) { return f.contact.distance <= 0; });
      if (!found) {
        ++missed;
        ADD_FAILURE() << "world " << worlds << ", " << what << ": the reference touches at "
                      << touching << " of its states, CheckMotion found nothing";
      }
    };
    for (int m = 0; m < 300 && contacts < kWanted && missed <= 10; ++m) {
      Motion motion;
      motion.q0 = centre;
      for (int i = 0; i < kDof; ++i) motion.q0[i] += 0.15 * uniform(engine);
      motion.q1 = motion.q0;
      for (int i = 0; i < kDof; ++i) motion.q1[i] += 0.12 * uniform(engine);
      if (touches(motion.q0) || touches(motion.q1)) continue;
      ++trials;
      const int touching = touching_states(motion);
      if (touching == 0) continue;
      check(motion, touching, "random motion");
      if (contacts % 3 != 0) continue;
      // A grazing pass: the motion turned about axis 1 by δ, bisected between a δ whose
      // motion touches and one whose does not (both samples clear throughout), down to a
      // contact the reference sees at a state or two: an edge or corner brushing past.
      const auto turned = [&](double delta) {
        Motion t = motion;
        t.q0[0] += delta;
        t.q1[0] += delta;
        return t;
      };
      const double away = uniform(engine) < 0 ? -0.06 : 0.06;
      Motion far = turned(away);
      if (touches(far.q0) || touches(far.q1) || touching_states(far) != 0) continue;
      double lo = 0, hi = away;
      int lo_touching = touching;
      bool clear_ends = true;
      for (int step = 0; step < 16 && lo_touching > 1; ++step) {
        const double mid = 0.5 * (lo + hi);
        const Motion t = turned(mid);
        if (touches(t.q0) || touches(t.q1)) {
          clear_ends = false;
          break;
        }
        const int n = touching_states(t);
        if (n > 0) {
          lo = mid;
          lo_touching = n;
        } else {
          hi = mid;
        }
      }
      if (clear_ends && lo != 0) check(turned(lo), lo_touching, "grazing motion");
    }
  }
  std::printf(
      "%d contacts between clear samples in %d random motions and their grazing turns (%d "
      "worlds), %d grazing (at most 2 of 255 reference states), %d missed\n",
      contacts, trials, worlds, grazing, missed);
  EXPECT_GE(contacts, kWanted);
  EXPECT_GT(grazing, kWanted / 100);
  EXPECT_EQ(missed, 0);
}

}  // namespace
}  // namespace cellpath::core
