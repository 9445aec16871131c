#include "proto/joint_sample_chunks.h"

namespace cellpath::api {

v1::JointSampleChunk SliceJointSamples(const v1::JointSampleChunk& samples, int first, int count) {
  v1::JointSampleChunk slice;
  slice.set_sample_count(count);
  const auto copy = [&](const auto& from, int per_sample, auto* to) {
    if (from.empty()) return;
    to->Add(from.begin() + per_sample * first, from.begin() + per_sample * (first + count));
  };
  copy(samples.times_s(), 1, slice.mutable_times_s());
  copy(samples.joint_positions_deg(), 6, slice.mutable_joint_positions_deg());
  copy(samples.joint_velocities_deg_per_s(), 6, slice.mutable_joint_velocities_deg_per_s());
  copy(samples.joint_accelerations_deg_per_s2(), 6, slice.mutable_joint_accelerations_deg_per_s2());
  copy(samples.moves(), 1, slice.mutable_moves());
  copy(samples.source_lines(), 1, slice.mutable_source_lines());
  return slice;
}

}  // namespace cellpath::api
