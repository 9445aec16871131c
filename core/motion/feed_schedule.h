#pragma once
/// The feed schedule: the time warp x(t) from real time t to the path's nominal time x (the
/// time the path takes at its programmed feeds), planned with look-ahead so that the joint
/// limits hold along the whole path. σ = ẋ is the fraction of the programmed feed: 1 where
/// nothing binds, never more.
///
/// The path (core/motion/feed_limits.h) gives, stretch by stretch of x, what the warp may
/// do there: σ ≤ cap, |σ̇| ≤ A, |σ̈| ≤ J (FeedLimit). With the path's nominal joint
/// derivatives q' = dq/dx, q'', q''' the real ones are
///   q̇ = q'σ,  q̈ = q''σ² + q'σ̇,  q⃛ = q'''σ³ + 3q''σσ̇ + q'σ̈,
/// so bounds on σ, σ̇ and σ̈ per stretch bound every joint's velocity, acceleration and jerk.
///
/// The warp is built so that those bounds hold wherever x(t) is, not only at samples:
///  1. Erosion: each stretch takes the smallest cap e found within W·e on either side of it
///     (the mean's reach in x where ẋ ≤ e), and the smallest A (A ≤ J·W/2 first) within
///     W·(the largest eroded cap within W).
///  2. An acceleration-limited speed profile over the stretches' ends, by a backward and a
///     forward pass (σ² changes by at most 2·A·Δx over a stretch), σ = 0 at both ends of the
///     path. Its plan time τ(t) is piecewise quadratic: constant σ̇ per stretch.
///  3. x(t) = (1/W)·∫_{t−W}^{t} τ(s) ds, the moving average of τ over W. Then ẋ, ẍ are the
///     window's mean σ and σ̇, and x⃛ = (σ̇(t) − σ̇(t−W))/W, so |ẋ| ≤ cap, |ẍ| ≤ A and
///     |x⃛| ≤ 2A/W ≤ J at x(t): every τ(s) of the window lies within W of x(t) (σ ≤ 1), which
///     the erosion covers. The warp is analytic (piecewise cubic); its derivatives are exact.
///     The path starts and ends at rest with zero acceleration, and the real duration is the
///     plan's plus W. A stop (AppendStop) is an end and a start in one: σ = 0 there, and the
///     plan time holds for W plus the dwell, so the warp rests for the dwell.
/// Look-ahead is bounded: the passes run over the stretches appended so far, as if the path
/// stopped at the last one. What that assumed stop cannot change (a point from which
/// stopping at full feed takes less than its distance to the last stretch) and whose erosion
/// window is complete is committed and never changes; the rest is planned again as more of
/// the path arrives. Memory: the stretches within the stopping distance and the window of
/// the end, and the committed pieces not released.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <vector>

namespace cellpath::core {

/// What bounds the feed in a stretch.
enum class FeedBinding : uint8_t {
  kNone,          ///< nothing below the programmed feed
  kFeed,          ///< the programmed feed (the tip's speed in a blend)
  kVelocity,      ///< a joint's velocity limit
  kAcceleration,  ///< a joint's acceleration limit
  kJerk,          ///< a joint's jerk limit
};

/// Stable lower-case name ("velocity", "acceleration", ...).
const char* FeedBindingName(FeedBinding binding);

/// The limits of the warp over one stretch of the path, [previous x_end, x_end).
struct FeedLimit {
  double x_end = 0;                                               ///< [s of nominal time]
  double cap = 1;                                                 ///< max σ, in (0, 1]
  double acceleration = std::numeric_limits<double>::infinity();  ///< max |σ̇| [1/s]
  double jerk = std::numeric_limits<double>::infinity();          ///< max |σ̈| [1/s²]
  FeedBinding binding = FeedBinding::kNone;                       ///< what sets cap
  int joint = -1;  ///< the joint that sets cap, −1: none
};

/// A stretch where the schedule runs below the programmed feed because a limit binds
/// (not the start and stop ramps).
struct FeedSlowdown {
  double x_begin = 0, x_end = 0;  ///< nominal time [s]
  double t_begin = 0, t_end = 0;  ///< real time where the feed leaves and regains σ = 1 [s]
  double min_speed = 1;           ///< smallest σ of the plan where a limit binds
  double cap = 1;                 ///< smallest cap
  FeedBinding binding = FeedBinding::kNone;
  int joint = -1;
  double time_lost = 0;  ///< [s] against σ = 1
};

class FeedSchedule {
 public:
  FeedSchedule() = default;
  /// @param window W [s], > 0.
  explicit FeedSchedule(double window);

  double window() const { return window_; }

  /// Appends the limits of the next stretch (x_end increasing, cap > 0).
  void Append(const FeedLimit& limit);
  /// The path comes to rest at appended() (σ = 0 there: a stop) and stays `dwell` seconds
  /// (≥ 0) before it goes on; before the first Append, a dwell at the start. The plan time
  /// holds for W + dwell, so that the warp, the window's mean, arrives with ẋ = ẍ = 0 and
  /// rests for the dwell.
  void AppendStop(double dwell);
  /// The x_end of the last stretch appended (0 before the first).
  double appended() const { return x_known_; }
  /// Plans with what is appended; `finished`: the path ends at appended(). After a finished
  /// Plan nothing more may be appended.
  void Plan(bool finished);

  bool finished() const { return finished_; }
  /// Real time up to which Evaluate is final [s] (+∞ once finished).
  double covered() const;
  /// Real duration [s]: +∞ until finished.
  double duration() const;
  /// Nominal time of the path planned so far to its committed end.
  double committed_x() const { return x_committed_; }

  /// x, ẋ, ẍ (and x⃛) at real time t ≤ covered(), clamped to [0, duration()].
  void Evaluate(double t, double* x, double* x_dot, double* x_ddot,
                double* x_dddot = nullptr) const;

  /// Drops what no Evaluate at t or later needs.
  void Release(double t);

  /// Moves the slow-down stretches committed so far to *out, in path order. A stretch still
  /// open at the committed end is held back until it closes (or the path is finished).
  void TakeSlowdowns(std::vector<FeedSlowdown>* out);

  /// A slow-down stretch has begun in what is committed and not closed yet; where it begins.
  /// (A stretch longer than 5 s is reported in 5 s pieces.)
  bool slowdown_open() const { return in_slowdown_; }
  double slowdown_begin() const { return slowdown_.x_begin; }
  double slowdown_begin_time() const { return slowdown_.t_begin; }

  /// Plan time lost against σ = 1 over everything committed [s] (the ramps included).
  double time_lost() const { return time_lost_; }

 private:
  struct Cell {
    double x0 = 0, x1 = 0, cap = 1, acceleration = 0;
    bool stop = false;  // at rest at x1, for `dwell` [s]
    double dwell = 0;
    FeedBinding binding = FeedBinding::kNone;
    int joint = -1;
    // Eroded by the window (final once x1 + W ≤ appended(), or finished).
    double cap_eroded = 1, acceleration_eroded = 0;
    FeedBinding binding_eroded = FeedBinding::kNone;
    int joint_eroded = -1;
  };
  // A piece of the plan time τ(t): τ = x0 + v0·h + a·h²/2 for h = t − t0 ∈ [0, dt].
  struct Piece {
    double t0 = 0, dt = 0, x0 = 0, v0 = 0, a = 0;
    long double integral0 = 0;  // ∫_0^{t0} τ (extended precision: differences of it are taken)
  };

  void Erode(size_t from);
  void Commit(size_t count);
  void CommitCell(const Cell& c, double v0, double v1, bool last);
  // A piece at rest at x for dt (a stop's hold).
  void CommitHold(double x, double dt);
  // Splits the last cell in two (a stretch from rest to rest needs a point between).
  void SplitLast();
  // τ, σ, σ̇ of the plan at plan time s, and ∫_0^s τ.
  void PlanState(double s, double* tau, double* sigma, double* sigma_dot,
                 long double* integral) const;

  double window_ = 0.1;
  std::deque<Cell> cells_;  // [0, open_) committed (kept for erosion), [open_, end) open
  size_t open_ = 0;
  double x_known_ = 0, x_committed_ = 0;
  double v_committed_ = 0;  // σ at x_committed_
  bool finished_ = false;
  double initial_dwell_ = 0;  // a dwell before the first stretch [s]
  int cells_since_rest_ = 0;  // cells appended since the start or the last stop
  std::deque<Piece> pieces_;
  double t_committed_ = 0;  // plan time at x_committed_
  long double integral_committed_ = 0;
  double time_lost_ = 0;
  // Scratch of Plan (kept to avoid reallocations).
  std::vector<double> backward_, stop_, forward_;
  std::deque<size_t> window_min_cap_, window_min_acceleration_;
  // The slow-down stretch being built, and those closed.
  bool in_slowdown_ = false;
  FeedSlowdown slowdown_;
  std::vector<FeedSlowdown> slowdowns_;
};

}  // namespace cellpath::core
