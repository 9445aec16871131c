#pragma once
// The sampled trajectory as CSV (`cellpath plan --out`), read back by `cellpath validate
// --trajectory`, and the samples the plot keeps.
//
// Columns: t_s, j1_deg … j6_deg, j1_deg_per_s … j6_deg_per_s, j1_deg_per_s2 … j6_deg_per_s2,
// x_mm, y_mm, z_mm (TCP position), i, j, k (tool axis), qw, qx, qy, qz (TCP orientation),
// feed_mm_per_s, deviation_mm, move (toolpath waypoint index), line (its source line),
// blend (corner index, −1 outside corners), flags (SampleFlag bits).

#include <cstdio>
#include <string>
#include <vector>

#include "cellpath/v1/trajectory_service.pb.h"
#include "client/plot.h"

namespace cellpath::client {

class TrajectoryCsvWriter {
 public:
  explicit TrajectoryCsvWriter(const std::string& path);
  ~TrajectoryCsvWriter();
  TrajectoryCsvWriter(const TrajectoryCsvWriter&) = delete;
  TrajectoryCsvWriter& operator=(const TrajectoryCsvWriter&) = delete;

  bool ok() const { return file_ != nullptr && !failed_; }
  /// Appends the chunk's samples; `chunk` passes SampleChunkError (RunPlanCall checks it).
  void Write(const v1::SampleChunk& chunk);
  /// Writes the last line, a comment saying whether the file is whole:
  /// `# complete: N samples, the last at t_s T` or `# incomplete: <why>` (IncompleteSentence).
  /// A file without it was cut short before its writer finished (the client was killed).
  /// Readers skip `#` lines (ReadJointTrajectoryCsv does).
  void WriteFooter(const std::string& text);
  /// Flushes and closes; false when anything failed to write.
  bool Close();

 private:
  std::FILE* file_ = nullptr;
  bool failed_ = false;
};

/// Reads a joint trajectory CSV with a header row naming at least t_s and j1_deg … j6_deg
/// (any order; j*_deg_per_s, j*_deg_per_s2, move and line are used when present, other
/// columns ignored). False with a message naming the file, line and column.
bool ReadJointTrajectoryCsv(const std::string& path, v1::JointSampleChunk* samples,
                            std::string* error);

}  // namespace cellpath::client
