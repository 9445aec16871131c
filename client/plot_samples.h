#pragma once
// The samples a plot keeps of a trajectory that streams by (`cellpath plan --plot`): a
// bounded selection, whatever the trajectory's length, from which client/plot.h draws the
// same picture as from every sample.
//
// Kept: per time bucket (kTimeBuckets over the time so far, merged pairwise as time grows,
// so at least kTimeBuckets / 2 over the whole trajectory, several per pixel column) the
// samples where each drawn curve (feed, programmed feed, deviation, joint positions,
// velocities, accelerations) has its minimum and its maximum, and the bucket's first and
// last sample and blend edges; along the tip path, a sample each time the tip has moved
// a step from the last one kept (the step doubles whenever more than kPathPoints are kept);
// the samples where a validation flag turns on (where events start, for their markers; the
// first kAnchors); and every sample of the corner blend that deviates most (up to kRun), for
// the zoom. About 60 MB at most, usually a few.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cellpath/v1/trajectory_service.pb.h"
#include "client/plot.h"

namespace cellpath::client {

class PlotSampleReducer {
 public:
  static constexpr std::size_t kTimeBuckets = 4096;
  static constexpr std::size_t kPathPoints = 20'000;
  static constexpr std::size_t kAnchors = 5'000;
  static constexpr std::size_t kRun = 20'000;

  /// `s` the next sample in time order, `flags` its SampleChunk.status_flags.
  void Add(const PlotSample& s, std::uint32_t flags);
  /// Add for each sample of `chunk` (which passes SampleChunkError), in the plot's units.
  void AddChunk(const v1::SampleChunk& chunk);
  /// Samples added so far.
  std::size_t seen() const { return seen_; }
  /// Samples kept now (bounded), and the memory they take [bytes] (vector capacities).
  std::size_t kept() const;
  std::size_t memory_bytes() const;
  /// The kept samples in time order, each once; the reducer is empty afterwards.
  std::vector<PlotSample> Finish();

 private:
  static constexpr int kCurves = 21;
  struct Bucket {
    std::vector<PlotSample> kept;
    // Per curve, the index in `kept` of its minimum and maximum (−1: no finite value yet).
    int min[kCurves], max[kCurves];
    double min_v[kCurves], max_v[kCurves];
    int first = -1, last = -1, blend_first = -1, blend_last = -1;
    void Clear();
    void Add(const PlotSample& s, bool blend_edge);
    void Compact();  // drops kept samples nothing refers to
  };
  static void Values(const PlotSample& s, double* values);
  void MergeBuckets();  // halves the resolution: pairs of buckets become one
  void AddPath(const PlotSample& s);

  std::size_t seen_ = 0;
  double t0_ = 0, width_ = 0;  // bucket k covers [t0 + k·width, t0 + (k+1)·width)
  std::vector<Bucket> buckets_;
  std::size_t bucket_ = 0;  // the one the last sample went to
  std::vector<PlotSample> path_;
  double step_mm_ = 0;  // along the path
  std::vector<PlotSample> anchors_;
  std::vector<PlotSample> run_, worst_run_;  // the blend being passed; the worst one so far
  double run_worst_ = -1, worst_ = -1;
  bool run_truncated_ = false;
  PlotSample worst_any_, previous_;
  bool has_worst_any_ = false;
  bool previous_blend_ = false;
  std::uint32_t previous_flags_ = 0;
};

}  // namespace cellpath::client
