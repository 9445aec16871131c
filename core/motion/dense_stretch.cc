#include "core/motion/dense_stretch.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/geometry/pose.h"

namespace cellpath::core {
namespace {

// Neighbouring chords of a dense stretch differ in duration by at most this factor.
constexpr double kMaxChordRatio = 4.0;
// The share of the tolerance a joined chord may use (its blends get the rest).
constexpr double kJoinShare = 0.5;

double Angle(const Vector3& a, const Vector3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

// Angle from unit vector o to the great-circle arc a → b (|a, b| < 90°).
double AngleToArc(const Vector3& o, const Vector3& a, const Vector3& b) {
  const Vector3 n_raw = a.cross(b);
  const double s = n_raw.norm();
  if (s < 1e-12) return Angle(o, a);
  const Vector3 n = n_raw / s;
  const Vector3 p = o - n * n.dot(o);
  const bool after_a = a.cross(p).dot(n) >= 0.0;
  const bool before_b = p.cross(b).dot(n) >= 0.0;
  if (p.norm() > 1e-12 && after_a && before_b) return std::asin(std::min(1.0, std::abs(n.dot(o))));
  return std::min(Angle(o, a), Angle(o, b));
}

// Duration of the move from a to b at b's feeds (as MakeLinearMove computes it).
double MoveDuration(const JoinPoint& a, const JoinPoint& b) {
  const double length = (b.waypoint.p - a.waypoint.p).norm();
  const double angle = RotationAngle(a.waypoint.R, b.waypoint.R);
  return std::max(length / b.feed, angle / b.angular_feed);
}

}  // namespace

DenseStretchJoiner::DenseStretchJoiner(double tolerance, double angular_tolerance, bool enabled)
    : tolerance_(tolerance), angular_tolerance_(angular_tolerance), enabled_(enabled) {}

bool DenseStretchJoiner::DenseCorner(const JoinPoint& before, const JoinPoint& at,
                                     const JoinPoint& after) const {
  // A stop is the end of a stretch: the tool comes to rest there as programmed.
  if (at.waypoint.stop != StopKind::kNone) return false;
  const double D1 = MoveDuration(before, at), D2 = MoveDuration(at, after);
  if (!(D1 > 0 && D2 > 0)) return false;
  // Dense CAM output has chords of similar length; a short move next to a long one is a
  // feature's edge, kept as a corner.
  if (std::max(D1, D2) > kMaxChordRatio * std::min(D1, D2)) return false;
  const Vector3 v1 = (at.waypoint.p - before.waypoint.p) / D1;
  const Vector3 v2 = (after.waypoint.p - at.waypoint.p) / D2;
  const Vector3 o0 = before.waypoint.R.col(2), o1 = at.waypoint.R.col(2),
                o2 = after.waypoint.R.col(2);
  const Vector3 w1 = o0.cross(o1).normalized() * (Angle(o0, o1) / D1);
  const Vector3 w2 = o1.cross(o2).normalized() * (Angle(o1, o2) / D2);
  const double dv = (v2 - v1).norm();
  double dw = 0;
  if (w1.allFinite() && w2.allFinite()) dw = (w2 - w1).norm();
  // A point on a straight line with the tool unchanged is no corner (the planner blends
  // nothing there): joining it would gain nothing and lose the move it ends.
  if (dv < 1e-12 && dw < 1e-12) return false;
  // Eq. 17's blend duration at the programmed feed, against the room its moves give.
  double T = std::numeric_limits<double>::infinity();
  if (dv > 0) T = std::min(T, 144.0 * tolerance_ / (13.0 * dv));
  if (dw > 0) T = std::min(T, 144.0 * angular_tolerance_ / (13.0 * dw));
  return T > std::min(D1, D2);
}

bool DenseStretchJoiner::Joinable(const JoinPoint& end, double* deviation,
                                  double* angular_deviation) const {
  const JoinPoint& a = chain_.front().point;
  const Vector3 oa = a.waypoint.R.col(2), ob = end.waypoint.R.col(2);
  if (Angle(oa, ob) > 0.5 * std::numbers::pi) return false;
  const double d_max = kJoinShare * tolerance_, e_max = kJoinShare * angular_tolerance_;
  double d = 0, e = 0;
  for (size_t k = 1; k < chain_.size(); ++k) {
    const JoinPoint& i = chain_[k].point;
    if (!chain_[k].dense || i.feed != end.feed || i.angular_feed != end.angular_feed) return false;
    d = std::max(d, DistanceToSegment(i.waypoint.p, a.waypoint.p, end.waypoint.p));
    if (d > d_max) return false;
    e = std::max(e, AngleToArc(i.waypoint.R.col(2), oa, ob));
    if (e > e_max) return false;
  }
  *deviation = d;
  *angular_deviation = e;
  return true;
}

void DenseStretchJoiner::Emit(JoinedPoint* out) {
  out->point = chain_.back().point;
  out->joined = static_cast<int>(chain_.size()) - 2;
  out->deviation = deviation_;
  out->angular_deviation = angular_deviation_;
  const JoinPoint kept = chain_.back().point;
  chain_.assign(1, Link{kept, true});
  deviation_ = angular_deviation_ = 0;
}

absl::StatusOr<bool> DenseStretchJoiner::Next(const Source& source, JoinedPoint* out) {
  for (;;) {
    JoinPoint p;
    bool got = false;
    if (has_pending_) {
      p = pending_;
      has_pending_ = false;
      got = true;
    } else if (!exhausted_) {
      absl::StatusOr<bool> more = source(&p);
      if (!more.ok()) return more.status();
      got = *more;
      if (!got) exhausted_ = true;
    }
    if (!got) {
      if (chain_.size() > 1) {
        Emit(out);
        return true;
      }
      return false;
    }
    if (!started_ || !enabled_) {
      started_ = true;
      chain_.assign(1, Link{p, true});
      *out = JoinedPoint{p, 0, 0, 0};
      return true;
    }
    if (chain_.size() == 1) {
      chain_.push_back(Link{p, true});
      continue;
    }
    // p as the chain's new end: its present end becomes a dropped point, whose corner p
    // completes.
    Link& last = chain_.back();
    last.dense = DenseCorner(chain_[chain_.size() - 2].point, last.point, p);
    double d = 0, e = 0;
    if (last.dense && static_cast<int>(chain_.size()) <= kMaxJoined && Joinable(p, &d, &e)) {
      chain_.push_back(Link{p, true});
      deviation_ = d;
      angular_deviation_ = e;
      continue;
    }
    last.dense = true;  // it is kept: its corner is blended
    pending_ = p;
    has_pending_ = true;
    Emit(out);
    return true;
  }
}

}  // namespace cellpath::core
