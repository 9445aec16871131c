#include "bench/time_optimal_reference.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace cellpath::bench {
namespace {

constexpr int kDof = core::kDof;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// A chord shorter than this fraction of the longest one joins its two points into one node.
constexpr double kMergeFraction = 1e-12;
// Cap of x = ‖q̇‖², so that no sum of x overflows where no limit bounds the speed.
constexpr double kMaxX = 1e200;

// The constraints of one stage, from node i to node i+1 over the chord of length h, in the
// variables x = w_i², x' = w_i+1² (w = ‖q̇‖, the speed along the joint-space arc length σ)
// with u = dw/dt = (x' − x) / 2h constant over the chord.
//
// At the chord's midpoint (second order) q̈_j = t_j u + k_j (x + x')/2 with t = the chord's
// direction and k = the mean of the curvatures at its two nodes, so the acceleration limit
// is the band |P_j (x' − x) + K_j x| ≤ a_j with P_j = t_j/2h + k_j/2 and K_j = k_j, i.e.
// α_j x − β_j ≤ x' ≤ α_j x + β_j with α_j = 1 − K_j/P_j and β_j = a_j/|P_j|. A joint with
// P_j = 0 (or so small that α_j or β_j overflows) bounds x alone: |K_j − P_j| x ≤ a_j.
//
// At node i: the velocity limits, the cap on w, and the maximum velocity curve of the
// acceleration limits (there is some u with |t_j u + k_j x| ≤ a_j for every j, with the
// node's tangent and curvature): for two joints, x ≤ (a_j |t_k| + a_k |t_j|) /
// |k_k t_j − k_j t_k|; for a joint that does not move along the path there (|t_j| ≤ 1e-9),
// x ≤ a_j / |k_j|. This is what stops the reference at a reversal, where the tangent is 0.
//
// Where α_j < 0 (the joint reverses within the chord), the upper line falls with x and a
// faster x_i would force a slower x_i+1; the greedy forward pass would then no longer give
// the fastest profile. That line is relaxed to its box, x' ≤ β_j and x ≤ β_j / −α_j (a
// superset: the reference stays a lower bound, and the change is confined to the chords
// where a joint reverses). Every upper bound of x' is then nondecreasing in x, which makes
// the greedy forward pass optimal and the duration monotone in every limit.
struct Stage {
  int lines = 0;
  std::array<double, kDof> alpha{}, beta{};
  std::array<double, kDof> P{}, K{};  // for α_k − α_j without cancellation
  std::array<bool, kDof> relaxed{};
  double x_max = kInfinity;  // the bounds on x alone
};

// A direction cosine at most this large is a joint that does not move along the path.
constexpr double kStillTangent = 1e-9;

void ComputeStage(const core::Joints& t, const core::Joints& k, double h,
                  const core::Joints& t_node, const core::Joints& k_node, double x_cap,
                  const std::array<double, kDof>& max_velocity,
                  const std::array<double, kDof>& max_acceleration, Stage* stage) {
  double x_max = x_cap;
  // Node i: velocity, and the maximum velocity curve.
  std::array<double, kDof> tangent;
  for (int j = 0; j < kDof; ++j) {
    const double abs_t = std::abs(t_node[j]);
    if (abs_t > 0) {
      const double v = max_velocity[j] / abs_t;  // +∞ for an unlimited joint
      x_max = std::min(x_max, v * v);
    }
    tangent[j] = abs_t <= kStillTangent ? 0.0 : t_node[j];
    if (tangent[j] == 0 && k_node[j] != 0) {
      x_max = std::min(x_max, max_acceleration[j] / std::abs(k_node[j]));
    }
  }
  for (int j = 0; j < kDof; ++j) {
    if (max_acceleration[j] == kInfinity || (tangent[j] == 0 && k_node[j] == 0)) continue;
    for (int l = j + 1; l < kDof; ++l) {
      if (max_acceleration[l] == kInfinity || (tangent[l] == 0 && k_node[l] == 0)) continue;
      if (tangent[j] == 0 && tangent[l] == 0) continue;  // each bounds x alone, above
      const double denominator = std::abs(k_node[l] * tangent[j] - k_node[j] * tangent[l]);
      if (denominator > 0) {
        x_max = std::min(x_max, (max_acceleration[j] * std::abs(tangent[l]) +
                                 max_acceleration[l] * std::abs(tangent[j])) /
                                    denominator);
      }
    }
  }
  // The chord: the acceleration bands at its midpoint.
  int lines = 0;
  for (int j = 0; j < kDof; ++j) {
    const double a = max_acceleration[j];
    if (a == kInfinity) continue;
    const double P = t[j] / (2 * h) + k[j] / 2, K = k[j];
    const double alpha = 1 - K / P, beta = a / std::abs(P);
    if (P != 0 && std::isfinite(alpha) && std::isfinite(beta)) {
      stage->alpha[lines] = alpha;
      stage->beta[lines] = beta;
      stage->P[lines] = P;
      stage->K[lines] = K;
      stage->relaxed[lines] = alpha < 0;
      if (alpha < 0) x_max = std::min(x_max, beta / -alpha);
      ++lines;
    } else if (K - P != 0) {
      x_max = std::min(x_max, a / std::abs(K - P));
    }
  }
  stage->lines = lines;
  stage->x_max = std::max(0.0, x_max);
}

// The top of the controllable set K_i (its bottom is 0: x = x' = 0 is always admissible):
// the largest x from which some x' in [0, x_next_max] is reached, by Fourier–Motzkin
// elimination of x' between every upper and every lower bound of it.
double ControllableMax(const Stage& stage, double x_next_max) {
  double x = stage.x_max;
  for (int k = 0; k < stage.lines; ++k) {
    const double alpha_k = stage.alpha[k], beta_k = stage.beta[k];
    if (alpha_k <= 0) continue;  // its lower line α_k x − β_k ≤ 0 ≤ x' holds for every x
    // x' ≤ x_next_max against x' ≥ α_k x − β_k.
    x = std::min(x, (x_next_max + beta_k) / alpha_k);
    for (int j = 0; j < stage.lines; ++j) {
      if (j == k) continue;
      const double beta_j = stage.beta[j];
      if (stage.relaxed[j]) {
        // x' ≤ β_j against x' ≥ α_k x − β_k.
        x = std::min(x, (beta_j + beta_k) / alpha_k);
        continue;
      }
      // x' ≤ α_j x + β_j against x' ≥ α_k x − β_k: (α_k − α_j) x ≤ β_j + β_k, with
      // α_k − α_j = K_j/P_j − K_k/P_k = (K_j P_k − K_k P_j) / (P_j P_k).
      const double difference =
          (stage.K[j] * stage.P[k] - stage.K[k] * stage.P[j]) / (stage.P[j] * stage.P[k]);
      if (difference > 0) x = std::min(x, (beta_j + beta_k) / difference);
    }
  }
  return std::max(0.0, x);
}

// The largest x' reachable from x: the greedy step of the forward pass.
double GreedyNext(const Stage& stage, double x, double x_next_max) {
  double next = x_next_max;
  for (int k = 0; k < stage.lines; ++k) {
    next = std::min(next, stage.relaxed[k] ? stage.beta[k] : stage.alpha[k] * x + stage.beta[k]);
  }
  return std::clamp(next, 0.0, x_next_max);
}

absl::Status CheckLimits(const std::array<double, kDof>& limits, const char* name) {
  for (int j = 0; j < kDof; ++j) {
    if (!(limits[j] > 0)) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, "[", j, "] must be > 0 (+inf for none), got ", limits[j]));
    }
  }
  return absl::OkStatus();
}

// The first joint whose value is not finite, or -1. (Checks build no message until one
// fails: nothing is allocated per point.)
int NonFiniteJoint(const core::Joints& q) {
  for (int j = 0; j < kDof; ++j) {
    if (!std::isfinite(q[j])) return j;
  }
  return -1;
}

absl::Status NonFiniteError(const char* field, size_t i, const char* member, const core::Joints& q,
                            int j) {
  return absl::InvalidArgumentError(
      absl::StrCat(field, "[", i, "].", member, "[", j, "] must be finite, got ", q[j]));
}

absl::Status CheckPath(std::span<const PathPoint> path) {
  if (path.size() < 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("path must have at least 3 points, got ", path.size()));
  }
  for (size_t i = 0; i < path.size(); ++i) {
    const PathPoint& p = path[i];
    if (!std::isfinite(p.s)) {
      return absl::InvalidArgumentError(absl::StrCat("path[", i, "].s must be finite, got ", p.s));
    }
    if (i > 0 && !(p.s > path[i - 1].s)) {
      return absl::InvalidArgumentError(absl::StrCat("path[", i, "].s must be greater than path[",
                                                     i - 1, "].s = ", path[i - 1].s, ", got ",
                                                     p.s));
    }
    if (int j = NonFiniteJoint(p.dq); j >= 0) return NonFiniteError("path", i, "dq", p.dq, j);
    if (int j = NonFiniteJoint(p.ddq); j >= 0) return NonFiniteError("path", i, "ddq", p.ddq, j);
    if (!(p.max_sdot >= 0)) {
      return absl::InvalidArgumentError(
          absl::StrCat("path[", i, "].max_sdot must be >= 0 (+inf for none), got ", p.max_sdot));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<ReferenceResult> TimeOptimalDuration(
    std::span<const PathPoint> path, const std::array<double, kDof>& max_velocity,
    const std::array<double, kDof>& max_acceleration) {
  if (absl::Status s = CheckPath(path); !s.ok()) return s;
  if (absl::Status s = CheckLimits(max_velocity, "max_velocity"); !s.ok()) return s;
  if (absl::Status s = CheckLimits(max_acceleration, "max_acceleration"); !s.ok()) return s;

  // The joint-space chords q(s_i+1) − q(s_i), by the cubic Hermite rule on dq and ddq (exact
  // for q of degree 4).
  const size_t n = path.size() - 1;
  std::vector<core::Joints> chord(n);
  std::vector<double> length(n);
  double longest = 0;
  for (size_t i = 0; i < n; ++i) {
    const double delta = path[i + 1].s - path[i].s;
    chord[i] = delta / 2 * (path[i].dq + path[i + 1].dq) +
               delta * delta / 12 * (path[i].ddq - path[i + 1].ddq);
    length[i] = chord[i].norm();
    if (!std::isfinite(length[i])) {
      return absl::InvalidArgumentError(absl::StrCat("path[", i + 1,
                                                     "]: the joint-space step from path[", i,
                                                     "] overflows (s, dq and ddq too large)"));
    }
    longest = std::max(longest, length[i]);
  }

  // Nodes: the grid with its chords of (nearly) zero length removed, so that a stretch where
  // q stands still is one node. node_end[m] = the last grid point of node m + 1 (the chord
  // from node m to m + 1 is chord[node_end[m] − 1]). A node's cap on w = ‖q̇‖ is the
  // tightest of its points': w ≤ ‖dq‖·max_sdot (no cap where max_sdot = +∞).
  std::vector<size_t> node_end;
  std::vector<double> node_cap;
  node_end.reserve(n + 1);
  node_cap.reserve(n + 1);
  bool zero_cap_inside = false;
  double cap = kInfinity;
  for (size_t i = 0; i <= n; ++i) {
    const double point_cap =
        path[i].max_sdot == kInfinity ? kInfinity : path[i].dq.norm() * path[i].max_sdot;
    cap = std::min(cap, point_cap);
    if (i > 0 && i < n && path[i].max_sdot == 0) zero_cap_inside = true;
    if (i == n || length[i] > kMergeFraction * longest) {
      node_end.push_back(i + 1);
      node_cap.push_back(cap);
      cap = kInfinity;
    }
  }
  const size_t m = node_end.size() - 1;  // stages
  ReferenceResult result;
  result.sdot.assign(n + 1, 0.0);
  result.t.assign(n + 1, 0.0);
  if (m == 0) return result;  // q stands still: no time at all
  if (m == 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("path moves over a single interval (path[", node_end[0] - 1, "] to path[",
                     node_end[0], "]): at least 2 intervals of motion are needed"));
  }

  // Tangent and curvature at a node from the unit chords e on either side: k = 2 (e_right −
  // e_left) / (h_left + h_right), t = (e_left + e_right) / 2, which is orthogonal to k as in
  // arc length and 0 at a reversal. The first and last node take their one chord's
  // direction and their neighbour's curvature.
  auto chord_of = [&](size_t from_node) -> size_t { return node_end[from_node] - 1; };
  auto node_geometry = [&](size_t node, core::Joints* t, core::Joints* k) {
    const size_t inner = std::clamp<size_t>(node, 1, m - 1);
    const size_t left = chord_of(inner - 1), right = chord_of(inner);
    const core::Joints unit_left = chord[left] / length[left];
    const core::Joints unit_right = chord[right] / length[right];
    *k = 2 * (unit_right - unit_left) / (length[left] + length[right]);
    if (node == 0) {
      *t = unit_left;
    } else if (node == m) {
      *t = unit_right;
    } else {
      *t = (unit_left + unit_right) / 2;
    }
  };
  auto stage_at = [&](size_t node, Stage* stage) {
    const size_t c = chord_of(node);
    core::Joints t_node, k_node, t_next, k_next;
    node_geometry(node, &t_node, &k_node);
    node_geometry(node + 1, &t_next, &k_next);
    const double w_cap = node_cap[node];
    ComputeStage(chord[c] / length[c], (k_node + k_next) / 2, length[c], t_node, k_node,
                 std::min(kMaxX, w_cap * w_cap), max_velocity, max_acceleration, stage);
    return length[c];
  };

  // Backward pass: x_max[i] = the top of the controllable set of node i, the largest x from
  // which the rest of the path can be followed to rest within the limits. Rest to rest:
  // w = 0 at the first and the last node.
  std::vector<double> x(m + 1, 0.0);  // x_max, then the optimum's x
  Stage stage;
  for (size_t i = m - 1; i > 0; --i) {
    stage_at(i, &stage);
    x[i] = ControllableMax(stage, x[i + 1]);
  }

  // Forward pass: from rest, the largest reachable x at each node that stays inside the
  // controllable set of the next one. The time of a stage is 2h / (w_i + w_i+1).
  std::vector<double> node_t(m + 1, 0.0);
  x[0] = 0;
  for (size_t i = 0; i < m; ++i) {
    const double h = stage_at(i, &stage);
    const double next = i + 1 == m ? 0.0 : GreedyNext(stage, x[i], x[i + 1]);
    const double speeds = std::sqrt(x[i]) + std::sqrt(next);
    node_t[i + 1] = node_t[i] + (speeds > 0 ? 2 * h / speeds : kInfinity);
    x[i + 1] = next;
  }

  // Back to the grid: ds/dt = w / ‖dq‖; where dq = 0 the motion does not set ds/dt: 0 where
  // the reference is at rest there, +∞ where it passes.
  size_t first = 0;
  for (size_t node = 0; node <= m; ++node) {
    const double w = std::sqrt(x[node]);
    for (size_t i = first; i < node_end[node]; ++i) {
      const double f = path[i].dq.norm();
      result.sdot[i] = f > 0 ? w / f : (w > 0 ? kInfinity : 0.0);
      result.t[i] = node_t[node];
    }
    first = node_end[node];
  }
  result.duration = node_t[m];
  result.feasible = !zero_cap_inside && std::isfinite(result.duration);
  if (!result.feasible) result.duration = kInfinity;
  return result;
}

absl::StatusOr<std::vector<PathPoint>> PathFromSamples(std::span<const core::JointSample> samples,
                                                       std::span<const double> feed_cap) {
  if (samples.size() < 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("samples must hold at least 3 samples, got ", samples.size()));
  }
  if (!feed_cap.empty() && feed_cap.size() != samples.size()) {
    return absl::InvalidArgumentError(absl::StrCat("feed_cap must hold one value per sample (",
                                                   samples.size(), ") or none, got ",
                                                   feed_cap.size()));
  }
  std::vector<PathPoint> path(samples.size());
  for (size_t i = 0; i < samples.size(); ++i) {
    const core::JointSample& sample = samples[i];
    if (!std::isfinite(sample.t)) {
      return absl::InvalidArgumentError(
          absl::StrCat("samples[", i, "].t must be finite, got ", sample.t));
    }
    if (i > 0 && !(sample.t > samples[i - 1].t)) {
      return absl::InvalidArgumentError(
          absl::StrCat("samples[", i, "].t must be greater than samples[", i - 1,
                       "].t = ", samples[i - 1].t, ", got ", sample.t));
    }
    if (int j = NonFiniteJoint(sample.joints.v); j >= 0) {
      return NonFiniteError("samples", i, "joints.v", sample.joints.v, j);
    }
    if (int j = NonFiniteJoint(sample.joints.a); j >= 0) {
      return NonFiniteError("samples", i, "joints.a", sample.joints.a, j);
    }
    PathPoint& p = path[i];
    p.s = sample.t;
    p.dq = sample.joints.v;
    p.ddq = sample.joints.a;
    if (!feed_cap.empty()) {
      if (!(feed_cap[i] >= 0)) {
        return absl::InvalidArgumentError(
            absl::StrCat("feed_cap[", i, "] must be >= 0 m/s (+inf for none), got ", feed_cap[i]));
      }
      if (!(sample.feed >= 0) || !std::isfinite(sample.feed)) {
        return absl::InvalidArgumentError(
            absl::StrCat("samples[", i, "].feed must be finite and >= 0 m/s, got ", sample.feed));
      }
      if (sample.feed > 1e-9) p.max_sdot = feed_cap[i] / sample.feed;
    }
  }
  return path;
}

}  // namespace cellpath::bench
