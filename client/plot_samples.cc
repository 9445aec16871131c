#include "client/plot_samples.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cellpath::client {
namespace {

// SampleChunk.status_flags bits a validation sets (core::SampleFlag): unreachable, and the
// joint limit, singularity, collision, clearance and deviation bits.
constexpr std::uint32_t kEventFlags = (1u << 2) | (0x1Fu << 4);

double Distance(const PlotSample& a, const PlotSample& b) {
  return std::sqrt((a.x_mm - b.x_mm) * (a.x_mm - b.x_mm) + (a.y_mm - b.y_mm) * (a.y_mm - b.y_mm) +
                   (a.z_mm - b.z_mm) * (a.z_mm - b.z_mm));
}

bool Finite3(const PlotSample& s) {
  return std::isfinite(s.x_mm) && std::isfinite(s.y_mm) && std::isfinite(s.z_mm);
}

}  // namespace

void PlotSampleReducer::Values(const PlotSample& s, double* values) {
  values[0] = s.feed_mm_per_s;
  values[1] = s.programmed_feed_mm_per_s > 0 ? s.programmed_feed_mm_per_s
                                             : std::numeric_limits<double>::quiet_NaN();
  values[2] = s.deviation_mm;
  for (int j = 0; j < kPlotJoints; ++j) {
    values[3 + j] = s.joint_positions_deg[j];
    values[9 + j] = s.joint_velocities_deg_per_s[j];
    values[15 + j] = s.joint_accelerations_deg_per_s2[j];
  }
}

void PlotSampleReducer::Bucket::Clear() {
  kept.clear();
  std::fill(std::begin(min), std::end(min), -1);
  std::fill(std::begin(max), std::end(max), -1);
  first = last = blend_first = blend_last = -1;
}

void PlotSampleReducer::Bucket::Add(const PlotSample& s, bool blend_edge) {
  double v[kCurves];
  Values(s, v);
  // Every sample goes in; Compact keeps the ones referred to (extremes, first, last, edges).
  const int index = static_cast<int>(kept.size());
  kept.push_back(s);
  for (int c = 0; c < kCurves; ++c) {
    if (!std::isfinite(v[c])) continue;
    if (min[c] < 0 || v[c] < min_v[c]) min[c] = index, min_v[c] = v[c];
    if (max[c] < 0 || v[c] > max_v[c]) max[c] = index, max_v[c] = v[c];
  }
  if (first < 0) first = index;
  last = index;
  if (blend_edge) {
    if (blend_first < 0) blend_first = index;
    blend_last = index;
  }
  if (kept.size() > 96) Compact();
}

void PlotSampleReducer::Bucket::Compact() {
  std::vector<int> remap(kept.size(), -1);
  std::vector<PlotSample> out;  // exactly as large as what it keeps: 4096 buckets wait
  const auto take = [&](int* index) {
    if (*index < 0) return;
    int& to = remap[static_cast<size_t>(*index)];
    if (to < 0) {
      to = static_cast<int>(out.size());
      out.push_back(kept[static_cast<size_t>(*index)]);
    }
    *index = to;
  };
  // In index order, so that `out` stays in time order.
  std::vector<int*> refs = {&first, &last, &blend_first, &blend_last};
  for (int c = 0; c < kCurves; ++c) refs.push_back(&min[c]), refs.push_back(&max[c]);
  std::sort(refs.begin(), refs.end(), [](const int* a, const int* b) { return *a < *b; });
  for (int* r : refs) take(r);
  out.shrink_to_fit();
  kept = std::move(out);
}

std::size_t PlotSampleReducer::kept() const {
  std::size_t n = path_.size() + anchors_.size() + run_.size() + worst_run_.size() + 1;
  for (const Bucket& b : buckets_) n += b.kept.size();
  return n;
}

std::size_t PlotSampleReducer::memory_bytes() const {
  std::size_t n = path_.capacity() + anchors_.capacity() + run_.capacity() + worst_run_.capacity();
  for (const Bucket& b : buckets_) n += b.kept.capacity();
  return n * sizeof(PlotSample) + buckets_.capacity() * sizeof(Bucket);
}

void PlotSampleReducer::MergeBuckets() {
  std::vector<Bucket> merged(kTimeBuckets);
  for (Bucket& b : merged) b.Clear();
  for (std::size_t k = 0; k < buckets_.size(); ++k) {
    Bucket& from = buckets_[k];
    from.Compact();
    Bucket& to = merged[k / 2];
    // Re-adding in time order gives the merged minima, maxima, first, last and edges.
    const int blend_first = from.blend_first, blend_last = from.blend_last;
    for (std::size_t i = 0; i < from.kept.size(); ++i) {
      const int at = static_cast<int>(i);
      to.Add(from.kept[i], at == blend_first || at == blend_last);
    }
    to.Compact();
  }
  buckets_ = std::move(merged);
  width_ *= 2;
  bucket_ /= 2;
}

void PlotSampleReducer::AddPath(const PlotSample& s) {
  if (!Finite3(s)) return;
  if (!path_.empty() && Distance(path_.back(), s) < step_mm_ && previous_blend_ == s.in_blend) {
    return;
  }
  if (!path_.empty() && Distance(path_.back(), s) < step_mm_ / 4) return;
  path_.push_back(s);
  if (path_.size() <= kPathPoints) return;
  // Twice the step: keep what is a step apart (and the ends).
  step_mm_ = step_mm_ > 0 ? 2 * step_mm_ : 1e-3;
  std::vector<PlotSample> thinned;
  thinned.reserve(kPathPoints);
  for (std::size_t i = 0; i < path_.size(); ++i) {
    if (i == 0 || i + 1 == path_.size() || Distance(thinned.back(), path_[i]) >= step_mm_) {
      thinned.push_back(path_[i]);
    }
  }
  path_ = std::move(thinned);
}

void PlotSampleReducer::Add(const PlotSample& s, std::uint32_t flags) {
  if (!std::isfinite(s.t_s)) return;
  if (seen_ == 0) {
    t0_ = s.t_s;
    width_ = 1e-3;
    buckets_.assign(kTimeBuckets, Bucket());
    for (Bucket& b : buckets_) b.Clear();
  }
  ++seen_;
  while (s.t_s - t0_ >= width_ * static_cast<double>(kTimeBuckets)) MergeBuckets();
  const std::size_t k =
      std::min(kTimeBuckets - 1, static_cast<std::size_t>(std::max(0.0, (s.t_s - t0_) / width_)));
  const bool edge = seen_ == 1 || s.in_blend != previous_blend_;
  // A bucket the stream has left keeps only what is referred to.
  if (k != bucket_ && bucket_ < buckets_.size()) buckets_[bucket_].Compact();
  bucket_ = k;
  buckets_[k].Add(s, edge);
  AddPath(s);
  const std::uint32_t turned_on = flags & kEventFlags & ~previous_flags_;
  if (turned_on != 0 && anchors_.size() < kAnchors) anchors_.push_back(s);
  // The corner blend that deviates most, whole.
  if (s.in_blend) {
    if (run_.size() < kRun) {
      run_.push_back(s);
    } else {
      run_truncated_ = true;
    }
    if (std::isfinite(s.deviation_mm)) run_worst_ = std::max(run_worst_, s.deviation_mm);
  }
  if (!s.in_blend && previous_blend_) {
    if (run_worst_ > worst_) {
      worst_ = run_worst_;
      worst_run_.swap(run_);
    }
    run_.clear();
    run_worst_ = -1;
  }
  if (std::isfinite(s.deviation_mm) && Finite3(s) &&
      (!has_worst_any_ || s.deviation_mm > worst_any_.deviation_mm)) {
    worst_any_ = s;
    has_worst_any_ = true;
  }
  previous_ = s;
  previous_blend_ = s.in_blend;
  previous_flags_ = flags;
}

void PlotSampleReducer::AddChunk(const v1::SampleChunk& chunk) {
  const bool programmed = chunk.programmed_feeds_mm_per_s_size() == chunk.sample_count();
  PlotSample p;
  for (int i = 0; i < chunk.sample_count(); ++i) {
    p.t_s = chunk.times_s(i);
    for (int j = 0; j < kPlotJoints; ++j) {
      p.joint_positions_deg[j] = chunk.joint_positions_deg(6 * i + j);
      p.joint_velocities_deg_per_s[j] = chunk.joint_velocities_deg_per_s(6 * i + j);
      p.joint_accelerations_deg_per_s2[j] = chunk.joint_accelerations_deg_per_s2(6 * i + j);
    }
    p.x_mm = chunk.tcp_positions_mm(3 * i);
    p.y_mm = chunk.tcp_positions_mm(3 * i + 1);
    p.z_mm = chunk.tcp_positions_mm(3 * i + 2);
    p.feed_mm_per_s = chunk.feeds_mm_per_s(i);
    p.programmed_feed_mm_per_s = programmed ? chunk.programmed_feeds_mm_per_s(i) : 0;
    p.deviation_mm = chunk.deviations_mm(i);
    p.move = chunk.moves(i);
    p.in_blend = chunk.corner_indices(i) >= 0;
    Add(p, chunk.status_flags(i));
  }
}

std::vector<PlotSample> PlotSampleReducer::Finish() {
  if (previous_blend_ && run_worst_ > worst_) worst_run_.swap(run_);
  std::vector<PlotSample> out;
  for (Bucket& b : buckets_) {
    b.Compact();
    out.insert(out.end(), b.kept.begin(), b.kept.end());
  }
  out.insert(out.end(), path_.begin(), path_.end());
  out.insert(out.end(), anchors_.begin(), anchors_.end());
  out.insert(out.end(), worst_run_.begin(), worst_run_.end());
  if (has_worst_any_) out.push_back(worst_any_);
  std::stable_sort(out.begin(), out.end(),
                   [](const PlotSample& a, const PlotSample& b) { return a.t_s < b.t_s; });
  out.erase(std::unique(out.begin(), out.end(),
                        [](const PlotSample& a, const PlotSample& b) { return a.t_s == b.t_s; }),
            out.end());
  *this = PlotSampleReducer();
  return out;
}

}  // namespace cellpath::client
