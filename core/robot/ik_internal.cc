#include "core/robot/ik_internal.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace cellpath::core::ik_internal {

JointCopies::JointCopies(const RobotModel& robot) : robot_(&robot) {
  for (int i = 0; i < kDof; ++i) {
    const JointLimits& limits = robot.joints()[i].limits;
    narrow_[i] = limits.upper - limits.lower + 2 * kLimitTolerance < kTwoPi;
    lower_[i] = limits.lower - kLimitTolerance;
    upper_[i] = limits.upper + kLimitTolerance;
    k_first_[i] = std::ceil((lower_[i] - kPi) / kTwoPi);
    k_last_[i] = std::floor((upper_[i] + kPi) / kTwoPi);
    offset_first_[i] = kTwoPi * k_first_[i];
    offset_last_[i] = kTwoPi * k_last_[i];
    limit_lower_[i] = limits.lower;
    limit_upper_[i] = limits.upper;
    if (!narrow_[i]) wide_joints_[wide_count_++] = i;
  }
}

void JointCopies::CopyStage(const Joints& q, Joints* primary, std::array<double, kDof>* k_low,
                            std::array<double, kDof>* k_high, bool* valid, bool* multiple) const {
  // k_low = k_first_ + [q + 2π·k_first_ < lower], k_high = k_last_ − [q + 2π·k_last_ > upper],
  // primary = clamp(q + 2π·clamp(0, k_low, k_high)) onto the limits; all in doubles.
#if defined(__GNUC__)
  using V = double __attribute__((vector_size(16)));
  using M = long long __attribute__((vector_size(16)));
  const auto load = [](const double* p) {
    V v;
    std::memcpy(&v, p, sizeof(v));
    return v;
  };
  const auto store = [](V v, double* p) { std::memcpy(p, &v, sizeof(v)); };
  const auto select = [](M mask, V a, V b) {
    return reinterpret_cast<V>((mask & reinterpret_cast<M>(a)) | (~mask & reinterpret_cast<M>(b)));
  };
  const V one = {1.0, 1.0}, zero = {0.0, 0.0}, two_pi = {kTwoPi, kTwoPi};
  M any_invalid = {0, 0}, any_multiple = {0, 0};
  for (int i = 0; i < kDof; i += 2) {
    const V value = load(q.data() + i);
    const V first = load(k_first_.data() + i), last = load(k_last_.data() + i);
    const V low = first + select(value + load(offset_first_.data() + i) >= load(lower_.data() + i),
                                 zero, one);
    const V high =
        last - select(value + load(offset_last_.data() + i) <= load(upper_.data() + i), zero, one);
    any_invalid |= low > high;
    any_multiple |= high > low;
    V k = select(low > zero, low, zero);
    k = select(k > high, high, k);
    V x = value + two_pi * k;
    const V limit_lower = load(limit_lower_.data() + i),
            limit_upper = load(limit_upper_.data() + i);
    x = select(x < limit_lower, limit_lower, x);
    x = select(x > limit_upper, limit_upper, x);
    store(x, primary->data() + i);
    store(low, k_low->data() + i);
    store(high, k_high->data() + i);
  }
  *valid = (any_invalid[0] | any_invalid[1]) == 0;
  *multiple = (any_multiple[0] | any_multiple[1]) != 0;
#else
  *valid = true;
  *multiple = false;
  for (int i = 0; i < kDof; ++i) {
    const double value = q[i];
    double low, high;
    CopyRangeOf(i, value, &low, &high);
    *valid &= low <= high;
    *multiple |= high > low;
    const double k = std::min(std::max(0.0, low), high);
    (*primary)[i] = std::clamp(value + kTwoPi * k, limit_lower_[i], limit_upper_[i]);
    (*k_low)[i] = low;
    (*k_high)[i] = high;
  }
#endif
}

void JointCopies::Emit(const BaseSolutions& base, IkSolutions* solutions) const {
  // Pass 1 emits, per branch, the copy of every joint nearest zero; pass 2 the other
  // combinations while capacity lasts, so every branch is present even when copies overflow
  // IkSolutions. For a value v in [−π, π] the copies v + 2πk inside joint i's limits are
  // k ∈ [k_low, k_high] with k_low ∈ {k_first_, k_first_ + 1} and k_high ∈ {k_last_ − 1,
  // k_last_}: two comparisons per joint, no loop and no branch. The copy nearest zero is
  // k = clamp(0, k_low, k_high) (|v + 2πk| is convex in k with its minimum at k = 0).
  // Every branch's copies first (independent of each other), then the valid ones compacted
  // without branches.
  constexpr int kBase = BaseSolutions::kCapacity;
  static_assert(kBase < IkSolutions::kCapacity);
  std::array<Joints, kBase> primary;
  std::array<std::array<double, kDof>, kBase> k_low, k_high;  // [base solution][joint]
  std::array<bool, kBase> valid, multiple;
  const bool mimic = !robot_->mimic_joints().empty();
  for (int s = 0; s < base.count; ++s) {
    CopyStage(base.solutions[s].q, &primary[s], &k_low[s], &k_high[s], &valid[s], &multiple[s]);
  }
  std::array<int, kBase> source_of;  // base solution of each emitted one
  int emitted = solutions->count;
  for (int s = 0; s < base.count; ++s) {
    IkSolution& out = solutions->solutions[emitted];  // kept only when valid
    out.q = primary[s];
    out.configuration = base.solutions[s].configuration;
    source_of[emitted] = s;
    // With mimic joints a 2π copy of their master moves them too: every copy is checked
    // below, after all were made.
    emitted += valid[s] && (mimic || Admissible(primary[s])) ? 1 : 0;
  }
  const int first = solutions->count;
  solutions->count = emitted;  // base.count ≤ 16 < kCapacity
  EmitCopies(base, first, emitted, k_low, k_high, multiple, source_of, solutions);
  if (!mimic) return;
  int kept = first;
  for (int e = first; e < solutions->count; ++e) {
    if (Admissible(solutions->solutions[e].q))
      solutions->solutions[kept++] = solutions->solutions[e];
  }
  solutions->count = kept;
}

void JointCopies::EmitCopies(
    const BaseSolutions& base, int first, int emitted,
    const std::array<std::array<double, kDof>, BaseSolutions::kCapacity>& k_low,
    const std::array<std::array<double, kDof>, BaseSolutions::kCapacity>& k_high,
    const std::array<bool, BaseSolutions::kCapacity>& multiple,
    const std::array<int, BaseSolutions::kCapacity>& source_of, IkSolutions* solutions) const {
  for (int e = first; e < emitted; ++e) {
    const int s = source_of[e];
    if (!multiple[s]) continue;
    const Joints& value = base.solutions[s].q;
    const auto copy = [&](int i, int k) {
      return std::clamp(value[i] + kTwoPi * k, limit_lower_[i], limit_upper_[i]);
    };
    // The joints with more than one copy (usually one: axis 6), counted like an odometer
    // whose digits are the copies k ∈ [low, high] of each; `away` counts the digits off their
    // primary copy (0: the copy emitted already). Each copy is written joint by joint and
    // never read back: a solution patched in place and then copied stalls on store forwarding
    // (half of this function's time with six wide joints).
    std::array<int, kDof> joint, index, primary_k, low, high;
    int count = 0;
    for (int w = 0; w < wide_count_; ++w) {
      const int i = wide_joints_[w];
      if (k_high[s][i] <= k_low[s][i]) continue;
      joint[count] = i;
      low[count] = static_cast<int>(k_low[s][i]);
      high[count] = static_cast<int>(k_high[s][i]);
      index[count] = low[count];
      primary_k[count] = std::min(std::max(0, low[count]), high[count]);
      ++count;
    }
    if (count == 1) {  // the usual case (axis 6 alone): no odometer, no table
      const int i = joint[0];
      for (int k = low[0]; k <= high[0]; ++k) {
        if (k == primary_k[0]) continue;
        if (solutions->count == IkSolutions::kCapacity) return;
        IkSolution& out = solutions->solutions[solutions->count++];
        out = solutions->solutions[e];
        out.q[i] = copy(i, k);
      }
      continue;
    }
    // Every joint's copies in a table (a joint off the odometer: its primary value), so that
    // each solution is six loads and stores; a joint with more than kTable copies computes
    // them instead.
    constexpr int kTable = 4;
    const IkSolution& primary = solutions->solutions[e];
    std::array<std::array<double, kTable>, kDof> table;
    std::array<int, kDof> offset{};
    bool tabled = true;
    for (int i = 0; i < kDof; ++i) table[i][0] = primary.q[i];
    for (int w = 0; w < count; ++w) {
      tabled &= high[w] - low[w] < kTable;
      for (int k = low[w]; k <= high[w] && k - low[w] < kTable; ++k) {
        table[joint[w]][k - low[w]] = copy(joint[w], k);
      }
    }
    const Configuration configuration = primary.configuration;
    int away = 0;
    for (int w = 0; w < count; ++w) away += low[w] != primary_k[w] ? 1 : 0;
    while (true) {
      if (away != 0) {
        if (solutions->count == IkSolutions::kCapacity) return;
        IkSolution& out = solutions->solutions[solutions->count++];
        out.configuration = configuration;
        if (tabled) {
          for (int i = 0; i < kDof; ++i) out.q[i] = table[i][offset[i]];
        } else {
          for (int i = 0; i < kDof; ++i) out.q[i] = table[i][0];
          for (int w = 0; w < count; ++w) out.q[joint[w]] = copy(joint[w], index[w]);
        }
      }
      int w = 0;
      while (w < count && index[w] == high[w]) {
        away += (low[w] != primary_k[w] ? 1 : 0) - (high[w] != primary_k[w] ? 1 : 0);
        index[w] = low[w];
        offset[joint[w]] = 0;
        ++w;
      }
      if (w == count) break;
      away += (index[w] + 1 != primary_k[w] ? 1 : 0) - (index[w] != primary_k[w] ? 1 : 0);
      ++index[w];
      offset[joint[w]] = std::min(index[w] - low[w], kTable - 1);
    }
  }
}

void JointCopies::Nearest(const BaseSolutions& base, int from, const Joints& q_previous,
                          double* best_distance, Joints* best_q, int* best) const {
  for (int index = from; index < base.count; ++index) {
    const IkSolution& candidate = base.solutions[index];
    Joints q;
    bool ok = true;
    for (int i = 0; i < kDof && ok; ++i) {
      double low, high;
      CopyRangeOf(i, candidate.q[i], &low, &high);
      ok = low <= high;
      double k = low;
      if (!narrow_[i]) {  // the copy nearest q_previous; floor(x + 0.5) inlines, lround does not
        k = std::clamp(std::floor((q_previous[i] - candidate.q[i]) * kInverseTwoPi + 0.5), low,
                       high);
      }
      q[i] = std::clamp(candidate.q[i] + kTwoPi * k, limit_lower_[i], limit_upper_[i]);
    }
    if (!ok) continue;
    const double distance = (q - q_previous).squaredNorm();
    if (distance < *best_distance && Admissible(q)) {
      *best_distance = distance;
      *best_q = q;
      *best = index;
    }
  }
}

bool JointCopies::NearestCopies(const Joints& q, const Joints& q_previous, Joints* out) const {
  Joints result;
  for (int i = 0; i < kDof; ++i) {
    const double value = Wrap(q[i]);
    double low, high;
    CopyRangeOf(i, value, &low, &high);
    if (low > high) return false;
    const double k =
        std::clamp(std::floor((q_previous[i] - value) * kInverseTwoPi + 0.5), low, high);
    result[i] = std::clamp(value + kTwoPi * k, limit_lower_[i], limit_upper_[i]);
  }
  if (!Admissible(result)) return false;
  *out = result;
  return true;
}

}  // namespace cellpath::core::ik_internal
