// SampleChunkError: the column layout of a SampleChunk (RunPlanCall checks every chunk the
// server sends with it; the end-to-end tests run it on real streams).

#include <gtest/gtest.h>

#include "client/plan_stream.h"

namespace cellpath::client {
namespace {

// A consistent chunk of n samples.
v1::SampleChunk Chunk(int n) {
  v1::SampleChunk chunk;
  chunk.set_sample_count(n);
  for (int i = 0; i < n; ++i) {
    chunk.add_times_s(0.004 * i);
    for (int j = 0; j < 6; ++j) {
      chunk.add_joint_positions_deg(j);
      chunk.add_joint_velocities_deg_per_s(0);
      chunk.add_joint_accelerations_deg_per_s2(0);
    }
    for (int k = 0; k < 3; ++k) {
      chunk.add_tcp_positions_mm(k);
      chunk.add_tool_axes(k == 2 ? 1 : 0);
      chunk.add_configurations(1);
    }
    for (int k = 0; k < 4; ++k) chunk.add_tcp_orientations(k == 0 ? 1 : 0);
    chunk.add_feeds_mm_per_s(50);
    chunk.add_deviations_mm(0);
    chunk.add_moves(1);
    chunk.add_source_lines(3);
    chunk.add_corner_indices(-1);
    chunk.add_status_flags(0);
  }
  return chunk;
}

TEST(SampleChunkErrorTest, ConsistentChunksPass) {
  EXPECT_EQ(SampleChunkError(Chunk(0)), "");
  EXPECT_EQ(SampleChunkError(Chunk(1)), "");
  EXPECT_EQ(SampleChunkError(Chunk(1000)), "");
}

TEST(SampleChunkErrorTest, AShortOrLongColumnIsNamed) {
  v1::SampleChunk chunk = Chunk(3);
  chunk.mutable_tcp_orientations()->RemoveLast();
  EXPECT_EQ(SampleChunkError(chunk),
            "sample_chunk.tcp_orientations has 11 elements, not 12 for 3 samples");
  chunk = Chunk(3);
  chunk.add_status_flags(0);
  EXPECT_EQ(SampleChunkError(chunk),
            "sample_chunk.status_flags has 4 elements, not 3 for 3 samples");
  chunk = Chunk(3);
  chunk.set_sample_count(4);
  EXPECT_EQ(SampleChunkError(chunk), "sample_chunk.times_s has 3 elements, not 4 for 4 samples");
  chunk.set_sample_count(-1);
  EXPECT_EQ(SampleChunkError(chunk), "sample_chunk.sample_count is negative");
}

}  // namespace
}  // namespace cellpath::client
