#include "core/spin/spin_map.h"

#include <cmath>
#include <numbers>

#include "absl/strings/str_format.h"
#include "core/validate/singularity.h"

namespace cellpath::core {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180;

// Two IK solutions are the same pose of every body when they differ by whole turns only.
bool SameModuloTurns(const Joints& a, const Joints& b) {
  for (int i = 0; i < kDof; ++i) {
    const double d = (a[i] - b[i]) / (2 * kPi);
    if (std::abs(d - std::round(d)) > 1e-9) return false;
  }
  return true;
}

}  // namespace

const char* SpinBlockName(SpinBlock block) {
  switch (block) {
    case SpinBlock::kFeasible:
      return "feasible";
    case SpinBlock::kUnreachable:
      return "unreachable";
    case SpinBlock::kJointLimit:
      return "joint_limit";
    case SpinBlock::kSingularity:
      return "singularity";
    case SpinBlock::kCollision:
      return "collision";
  }
  return "?";
}

struct SpinMapper::Impl {
  Impl(const PlanContext& context_in, const CollisionWorld* world_in,
       const ValidationOptions& validation_in)
      : context(context_in),
        validation(validation_in),
        X_TF(context_in.X_FT.inverse()),
        one_turn(*context_in.robot) {
    for (int i = 0; i < kDof; ++i) one_turn.SetPositionLimits(i, -kPi, kPi);
    one_turn_ik = MakeIkSolver(one_turn);
    if (world_in != nullptr) checker = std::make_unique<CollisionChecker>(*world_in);
  }

  // Whether joint i's value q has a copy q + 2πk within the robot's limits.
  bool HasCopyWithinLimits(int i, double q) const {
    const JointLimits& limits = context.robot->joints()[i].limits;
    const double k = std::ceil((limits.lower - q) / (2 * kPi) - 1e-12);
    return q + 2 * kPi * k <= limits.upper + 1e-12;
  }

  // Keeps the solutions of `configuration` (all when null).
  void Keep(const Configuration* configuration) {
    if (configuration == nullptr) return;
    int kept = 0;
    for (int s = 0; s < solutions.count; ++s) {
      if (solutions.solutions[s].configuration == *configuration) {
        solutions.solutions[kept++] = solutions.solutions[s];
      }
    }
    solutions.count = kept;
  }

  SpinCell Classify(const Isometry3& X_BT, const Configuration* configuration) {
    const Isometry3 X_BF = X_BT * X_TF;
    SpinCell cell;
    context.ik->SolveAll(X_BF, &solutions);
    Keep(configuration);
    if (solutions.count == 0) {
      one_turn_ik->SolveAll(X_BF, &solutions);
      Keep(configuration);
      if (solutions.count == 0) return cell;  // unreachable
      cell.block = SpinBlock::kJointLimit;
      int fewest = kDof + 1;
      for (int s = 0; s < solutions.count; ++s) {
        int outside = 0, first = -1;
        for (int i = 0; i < kDof; ++i) {
          if (HasCopyWithinLimits(i, solutions.solutions[s].q[i])) continue;
          if (first < 0) first = i;
          ++outside;
        }
        if (outside < fewest) {
          fewest = outside;
          cell.joint = static_cast<std::int8_t>(first);  // −1: only a mimic joint is outside
        }
      }
      return cell;
    }
    // Every distinct pose of the arm once: 2π copies move no body.
    int distinct = 0;
    for (int s = 0; s < solutions.count; ++s) {
      bool seen = false;
      for (int d = 0; d < distinct && !seen; ++d) {
        seen = SameModuloTurns(solutions.solutions[s].q, poses[d]);
      }
      if (!seen) poses[distinct++] = solutions.solutions[s].q;
    }
    cell.block = SpinBlock::kSingularity;
    const IkFamily family = context.ik->family();
    for (int d = 0; d < distinct; ++d) {
      const Joints& q = poses[d];
      // The named measures first; the Jacobian only when none is named (or the family names
      // none), as the validation's rule asks.
      SingularityMeasures m = MeasureSingularities(*context.robot, context.X_FT, q, false);
      unsigned bits = Singularities(m, family, validation);
      if (bits == 0) {
        m.sigma_min = SmallestSingularValue(*context.robot, context.X_FT, q);
        bits = Singularities(m, family, validation);
      }
      if (bits != 0) {
        // The first singular solution's, unless a later one got as far as a collision.
        if (cell.block == SpinBlock::kSingularity && cell.singularities == 0) {
          cell.singularities = static_cast<std::uint8_t>(bits);
        }
        continue;
      }
      int a = -1, b = -1;
      if (checker != nullptr && checker->FirstContact(q, &a, &b)) {
        if (cell.block != SpinBlock::kCollision) {
          cell.block = SpinBlock::kCollision;
          cell.singularities = 0;
          cell.body_a = static_cast<std::int16_t>(a);
          cell.body_b = static_cast<std::int16_t>(b);
        }
        continue;
      }
      return SpinCell{SpinBlock::kFeasible, -1, 0, -1, -1};
    }
    return cell;
  }

  const PlanContext& context;
  ValidationOptions validation;
  Isometry3 X_TF;
  RobotModel one_turn;  // the robot with every joint within [−π, π]
  std::unique_ptr<IkSolver> one_turn_ik;
  std::unique_ptr<CollisionChecker> checker;
  IkSolutions solutions;
  std::array<Joints, IkSolutions::kCapacity> poses;
};

SpinMapper::SpinMapper(const PlanContext& context, const CollisionWorld* world,
                       const ValidationOptions& validation)
    : impl_(std::make_unique<Impl>(context, world, validation)) {}

SpinMapper::~SpinMapper() = default;

SpinCell SpinMapper::Classify(const Isometry3& X_BT, const Configuration* configuration) {
  return impl_->Classify(X_BT, configuration);
}

absl::StatusOr<SpinMap> SpinMapper::Map(std::span<const Waypoint> waypoints,
                                        const SpinMapOptions& options, const Interrupt* interrupt) {
  const double step = options.step;
  const double half_turns = kPi / step;
  if (!(step >= 0.1 * kDeg && step <= 90 * kDeg) ||
      std::abs(half_turns - std::round(half_turns)) > 1e-9 * half_turns) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "spin step must be in [0.1, 90] deg and divide 180 deg, got %.9g deg", step / kDeg));
  }
  if (options.configuration && impl_->context.ik->family() == IkFamily::kNumeric) {
    return absl::InvalidArgumentError(
        "configuration: the numeric IK family defines no configurations to keep");
  }
  const Configuration* configuration = options.configuration ? &*options.configuration : nullptr;
  const int half = static_cast<int>(std::round(half_turns));
  SpinMap map;
  map.programmed = half;
  for (int k = 0; k < 2 * half; ++k) map.spins.push_back((k - half) * (kPi / half));
  const size_t cells = waypoints.size() * map.spins.size();
  if (cells > kMaxCells) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the spin map would have %zu cells (%zu waypoints × %zu spins), more than %zu", cells,
        waypoints.size(), map.spins.size(), kMaxCells));
  }
  map.waypoints = static_cast<int>(waypoints.size());
  map.cells.resize(cells);
  const Isometry3& X_BP = impl_->context.X_BP;
  size_t index = 0;
  for (const Waypoint& w : waypoints) {
    if (interrupt != nullptr) {
      if (absl::Status status = interrupt->Check("spin map"); !status.ok()) return status;
    }
    Isometry3 X_PT = Isometry3::Identity();
    X_PT.translation() = w.p;
    for (const double spin : map.spins) {
      X_PT.linear() = w.R * Eigen::AngleAxisd(spin, Vector3::UnitZ()).toRotationMatrix();
      map.cells[index++] = impl_->Classify(X_BP * X_PT, configuration);
    }
  }
  return map;
}

}  // namespace cellpath::core
