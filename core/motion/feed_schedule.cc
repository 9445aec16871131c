#include "core/motion/feed_schedule.h"

#include <algorithm>
#include <cmath>

namespace cellpath::core {
namespace {

// Speeds are fractions of the programmed feed: below this a stretch counts as slowed down.
constexpr double kSlow = 1.0 - 1e-6;
// The smallest cap kept: a path may need to crawl (near a singularity), never to stop.
constexpr double kMinCap = 1e-6;
// The longest slow-down stretch reported as one, in plan time or nominal time [s].
constexpr double kMaxSlowdown = 5.0;

}  // namespace

const char* FeedBindingName(FeedBinding binding) {
  switch (binding) {
    case FeedBinding::kNone:
      return "none";
    case FeedBinding::kFeed:
      return "feed";
    case FeedBinding::kVelocity:
      return "velocity";
    case FeedBinding::kAcceleration:
      return "acceleration";
    case FeedBinding::kJerk:
      return "jerk";
  }
  return "none";
}

FeedSchedule::FeedSchedule(double window) : window_(window) {}

void FeedSchedule::Append(const FeedLimit& limit) {
  if (finished_ || !(limit.x_end > x_known_)) return;
  Cell c;
  c.x0 = x_known_;
  c.x1 = limit.x_end;
  c.cap = std::clamp(limit.cap, kMinCap, 1.0);
  if (std::isnan(limit.cap)) c.cap = kMinCap;
  // |σ̈| ≤ 2A/W after the moving average: A ≤ J·W/2 keeps the jerk bound.
  c.acceleration = std::min(limit.acceleration, 0.5 * limit.jerk * window_);
  if (!(c.acceleration > 0)) c.acceleration = 1e-9;
  c.binding = c.cap < kSlow ? limit.binding : FeedBinding::kNone;
  c.joint = c.cap < kSlow ? limit.joint : -1;
  cells_.push_back(c);
  x_known_ = limit.x_end;
  ++cells_since_rest_;
}

void FeedSchedule::SplitLast() {
  Cell second = cells_.back();
  const double mid = 0.5 * (second.x0 + second.x1);
  cells_.back().x1 = mid;
  cells_.back().stop = false;
  cells_.back().dwell = 0;
  second.x0 = mid;
  cells_.push_back(second);
}

void FeedSchedule::AppendStop(double dwell) {
  if (finished_) return;
  dwell = std::isfinite(dwell) ? std::max(0.0, dwell) : 0.0;
  if (cells_.empty()) {
    initial_dwell_ += dwell;
    return;
  }
  if (cells_.back().stop) {
    cells_.back().dwell += dwell;
    return;
  }
  // One stretch from rest to rest could not move (σ = 0 at both of its ends): split it.
  if (cells_since_rest_ == 1) SplitLast();
  cells_.back().stop = true;
  cells_.back().dwell = dwell;
  cells_since_rest_ = 0;
}

void FeedSchedule::Erode(size_t from) {
  const size_t n = cells_.size();
  if (from >= n) return;
  const double W = window_;
  // Pass 1: the smallest cap and A within W on either side (sliding windows): lower bounds
  // of the erosion below, and the whole answer where nothing lower is near.
  size_t lo = from;
  while (lo > 0 && cells_[lo - 1].x1 > cells_[from].x0 - W) --lo;
  window_min_cap_.clear();
  window_min_acceleration_.clear();
  size_t hi = lo;
  for (size_t i = from; i < n; ++i) {
    Cell& c = cells_[i];
    for (; hi < n && cells_[hi].x0 < c.x1 + W; ++hi) {
      while (!window_min_cap_.empty() && cells_[window_min_cap_.back()].cap >= cells_[hi].cap) {
        window_min_cap_.pop_back();
      }
      window_min_cap_.push_back(hi);
      while (!window_min_acceleration_.empty() &&
             cells_[window_min_acceleration_.back()].acceleration >= cells_[hi].acceleration) {
        window_min_acceleration_.pop_back();
      }
      window_min_acceleration_.push_back(hi);
    }
    while (cells_[window_min_cap_.front()].x1 <= c.x0 - W) window_min_cap_.pop_front();
    while (cells_[window_min_acceleration_.front()].x1 <= c.x0 - W) {
      window_min_acceleration_.pop_front();
    }
    c.cap_eroded = cells_[window_min_cap_.front()].cap;
    c.acceleration_eroded = cells_[window_min_acceleration_.front()].acceleration;
    c.binding_eroded = cells_[window_min_cap_.front()].binding;
    c.joint_eroded = cells_[window_min_cap_.front()].joint;
  }
  // Pass 2: the window's mean reaches only W·σ in x, and σ ≤ the eroded cap e there: cell
  // i's e needs only the cells within W·e of it to allow e, i.e. e = min(cap_i, min over j
  // of max(cap_j, d_ij / W)) with d_ij the distance between the cells. Scanned outwards
  // until d / W passes e (never below pass 1's value, which takes every cell within W).
  for (size_t i = from; i < n; ++i) {
    Cell& c = cells_[i];
    if (!(c.cap_eroded < c.cap)) continue;
    double e = c.cap;
    size_t arg = i;
    for (size_t l = i; l-- > 0;) {
      const double d = c.x0 - cells_[l].x1;
      if (d >= W * e) break;
      const double allowed = std::max(cells_[l].cap, d / W);
      if (allowed < e) e = allowed, arg = l;
    }
    for (size_t r = i + 1; r < n; ++r) {
      const double d = cells_[r].x0 - c.x1;
      if (d >= W * e) break;
      const double allowed = std::max(cells_[r].cap, d / W);
      if (allowed < e) e = allowed, arg = r;
    }
    c.cap_eroded = std::max(c.cap_eroded, e);
    c.binding_eroded = cells_[arg].binding;
    c.joint_eroded = cells_[arg].joint;
  }
  // The same for A, whose window reaches W·(the largest eroded cap within W).
  for (size_t i = from; i < n; ++i) {
    Cell& c = cells_[i];
    if (!(c.acceleration_eroded < c.acceleration)) continue;
    double reach = c.cap_eroded;
    for (size_t l = i; l-- > 0 && cells_[l].x1 > c.x0 - W && reach < 1.0;) {
      reach = std::max(reach, cells_[l].cap_eroded);
    }
    for (size_t r = i + 1; r < n && cells_[r].x0 < c.x1 + W && reach < 1.0; ++r) {
      reach = std::max(reach, cells_[r].cap_eroded);
    }
    if (reach >= 1.0) continue;
    double a = c.acceleration;
    for (size_t l = i; l-- > 0 && cells_[l].x1 > c.x0 - W * reach;) {
      a = std::min(a, cells_[l].acceleration);
    }
    for (size_t r = i + 1; r < n && cells_[r].x0 < c.x1 + W * reach; ++r) {
      a = std::min(a, cells_[r].acceleration);
    }
    c.acceleration_eroded = std::max(c.acceleration_eroded, a);
  }
}

void FeedSchedule::Plan(bool finished) {
  if (finished_) return;
  if (finished) {
    finished_ = true;
    // A last stretch of one cell from rest (the start or a stop) could not move (σ = 0 at
    // both of its ends): split it.
    if (cells_since_rest_ == 1) SplitLast();
  }
  Erode(open_);
  const size_t n = cells_.size() - open_;  // open cells; points 0 … n
  if (n == 0) return;
  backward_.assign(n + 1, 0.0);
  stop_.assign(n + 1, 0.0);
  forward_.assign(n + 1, 0.0);
  const auto cell = [&](size_t p) -> const Cell& { return cells_[open_ + p]; };
  // Backward: σ at each point from the (assumed or real) stop at the last one.
  for (size_t p = n; p-- > 0;) {
    const Cell& c = cell(p);
    const double d = 2.0 * c.acceleration_eroded * (c.x1 - c.x0);
    double cap = p == 0 ? v_committed_ : std::min(cell(p - 1).cap_eroded, c.cap_eroded);
    backward_[p] = std::min(cap, std::sqrt(backward_[p + 1] * backward_[p + 1] + d));
    stop_[p] = std::sqrt(stop_[p + 1] * stop_[p + 1] + d);
    if (p > 0 && cell(p - 1).stop) {
      // A stop: at rest here, and what comes before no longer depends on the assumed end.
      backward_[p] = 0;
      stop_[p] = std::numeric_limits<double>::infinity();
    }
  }
  // Forward from the committed point.
  forward_[0] = v_committed_;
  for (size_t p = 0; p < n; ++p) {
    const Cell& c = cell(p);
    const double d = 2.0 * c.acceleration_eroded * (c.x1 - c.x0);
    forward_[p + 1] = std::min(backward_[p + 1], std::sqrt(forward_[p] * forward_[p] + d));
  }
  size_t count = 0;
  if (finished_) {
    count = n;
  } else {
    // Point p is final when the assumed stop cannot reach it (stopping from full feed needs
    // less than the distance to it) and the erosion of its two cells is complete: their caps
    // read W ahead, their A the eroded caps W further.
    for (size_t p = n; p-- > 1;) {
      if (stop_[p] >= 1.0 && cell(p).x1 + 2.0 * window_ <= x_known_) {
        count = p;
        break;
      }
    }
  }
  Commit(count);
}

void FeedSchedule::Commit(size_t count) {
  for (size_t c = 0; c < count; ++c) {
    const bool last = finished_ && open_ + c + 1 == cells_.size();
    CommitCell(cells_[open_ + c], forward_[c], forward_[c + 1], last);
  }
  if (count == 0) return;
  v_committed_ = forward_[count];
  open_ += count;
  x_committed_ = cells_[open_ - 1].x1;
  // Keep what the erosion of the open cells reads.
  while (open_ > 0 && cells_.front().x1 <= x_committed_ - 2.0 * window_) {
    cells_.pop_front();
    --open_;
  }
  if (finished_ && open_ == cells_.size() && in_slowdown_) {
    if (slowdown_.binding != FeedBinding::kNone) slowdowns_.push_back(slowdown_);
    in_slowdown_ = false;
  }
}

void FeedSchedule::CommitHold(double x, double dt) {
  if (!(dt > 0)) return;
  Piece piece;
  piece.t0 = t_committed_;
  piece.dt = dt;
  piece.x0 = x;
  piece.integral0 = integral_committed_;
  pieces_.push_back(piece);
  integral_committed_ += static_cast<long double>(x) * static_cast<long double>(dt);
  t_committed_ += dt;
}

void FeedSchedule::CommitCell(const Cell& c, double v0, double v1, bool last) {
  if (pieces_.empty() && initial_dwell_ > 0) CommitHold(c.x0, initial_dwell_);
  const double dx = c.x1 - c.x0;
  // Both ends at rest happens only for a stretch that cannot move; crawl through it.
  const double sum = std::max(v0 + v1, 2.0 * kMinCap);
  const double dt = 2.0 * dx / sum;
  Piece piece;
  piece.t0 = t_committed_;
  piece.dt = dt;
  piece.x0 = c.x0;
  piece.v0 = v0;
  piece.a = (v1 - v0) / dt;
  piece.integral0 = integral_committed_;
  pieces_.push_back(piece);
  const long double T = static_cast<long double>(dt);
  integral_committed_ += static_cast<long double>(c.x0) * T +
                         static_cast<long double>(v0) * T * T / 2 +
                         static_cast<long double>(piece.a) * T * T * T / 6;
  t_committed_ += dt;
  time_lost_ += dt - dx;
  // Slow-down stretches: runs below the programmed feed that a cap causes.
  const bool slow = std::max(v0, v1) < kSlow;
  // A long stretch is reported in pieces, so that a job streaming it waits for a bounded
  // stretch only (IncrementalPlanner holds its samples until the stretch's note exists).
  if (slow && in_slowdown_ &&
      (t_committed_ - slowdown_.t_begin > kMaxSlowdown ||
       c.x1 - slowdown_.x_begin > kMaxSlowdown)) {
    if (slowdown_.binding != FeedBinding::kNone) slowdowns_.push_back(slowdown_);
    in_slowdown_ = false;
  }
  if (slow) {
    if (!in_slowdown_) {
      in_slowdown_ = true;
      slowdown_ = FeedSlowdown();
      slowdown_.x_begin = c.x0;
      // The warp is the window's mean of the plan: it leaves σ = 1 when the plan does and
      // is back W after the plan is.
      slowdown_.t_begin = piece.t0;
    }
    slowdown_.x_end = c.x1;
    slowdown_.t_end = t_committed_ + window_;
    slowdown_.time_lost += dt - dx;
    // The speed where a limit binds (not a start or stop ramp the stretch runs into).
    if (c.cap_eroded < kSlow) slowdown_.min_speed = std::min({slowdown_.min_speed, v0, v1});
    if (c.cap_eroded < kSlow && c.cap_eroded < slowdown_.cap) {
      slowdown_.cap = c.cap_eroded;
      slowdown_.binding = c.binding_eroded;
      slowdown_.joint = c.joint_eroded;
    }
  } else if (in_slowdown_) {
    in_slowdown_ = false;
    if (slowdown_.binding != FeedBinding::kNone) slowdowns_.push_back(slowdown_);
  }
  if (c.stop) {
    // At rest: a slow-down into the stop ends here. The hold is W (the warp's arrival) plus
    // the dwell; at the path's end the duration adds W itself.
    if (in_slowdown_) {
      in_slowdown_ = false;
      if (slowdown_.binding != FeedBinding::kNone) slowdowns_.push_back(slowdown_);
    }
    const double hold = c.dwell + (last ? 0.0 : window_);
    CommitHold(c.x1, hold);
    time_lost_ += hold - c.dwell;
  }
}

void FeedSchedule::TakeSlowdowns(std::vector<FeedSlowdown>* out) {
  out->insert(out->end(), slowdowns_.begin(), slowdowns_.end());
  slowdowns_.clear();
}

double FeedSchedule::covered() const {
  if (finished_ && open_ == cells_.size()) return std::numeric_limits<double>::infinity();
  return t_committed_;
}

double FeedSchedule::duration() const {
  if (finished_ && open_ == cells_.size()) return t_committed_ + window_;
  return std::numeric_limits<double>::infinity();
}

void FeedSchedule::PlanState(double s, double* tau, double* sigma, double* sigma_dot,
                             long double* integral) const {
  if (s <= 0 || pieces_.empty()) {
    *tau = *sigma = *sigma_dot = 0;
    *integral = 0;
    return;
  }
  if (s >= t_committed_) {
    // Past the committed end: only a finished path is read here (at rest at its end).
    *tau = x_committed_;
    *sigma = *sigma_dot = 0;
    *integral = integral_committed_ +
                static_cast<long double>(x_committed_) * static_cast<long double>(s - t_committed_);
    return;
  }
  auto it = std::upper_bound(pieces_.begin(), pieces_.end(), s,
                             [](double t, const Piece& p) { return t < p.t0; });
  if (it != pieces_.begin()) --it;
  const Piece& p = *it;
  const double h = std::clamp(s - p.t0, 0.0, p.dt);
  *tau = p.x0 + p.v0 * h + 0.5 * p.a * h * h;
  *sigma = p.v0 + p.a * h;
  *sigma_dot = p.a;
  const long double H = static_cast<long double>(h);
  *integral = p.integral0 + static_cast<long double>(p.x0) * H +
              static_cast<long double>(p.v0) * H * H / 2 +
              static_cast<long double>(p.a) * H * H * H / 6;
}

void FeedSchedule::Evaluate(double t, double* x, double* x_dot, double* x_ddot,
                            double* x_dddot) const {
  const double end = duration();
  if (std::isfinite(end)) t = std::min(t, end);
  if (!(t > 0)) t = 0;
  double tau1, sigma1, a1, tau0, sigma0, a0;
  long double i1, i0;
  PlanState(t, &tau1, &sigma1, &a1, &i1);
  PlanState(t - window_, &tau0, &sigma0, &a0, &i0);
  const double W = window_;
  *x = static_cast<double>((i1 - i0) / static_cast<long double>(W));
  // The mean lies between the window's ends; rounding must not take it outside.
  *x = std::clamp(*x, tau0, tau1);
  *x_dot = (tau1 - tau0) / W;
  *x_ddot = (sigma1 - sigma0) / W;
  if (x_dddot != nullptr) *x_dddot = (a1 - a0) / W;
}

void FeedSchedule::Release(double t) {
  const double keep = t - window_;
  while (pieces_.size() > 1 && pieces_[1].t0 <= keep) pieces_.pop_front();
}

}  // namespace cellpath::core
