#pragma once
// A joint trajectory CSV read chunk by chunk, for `cellpath validate --trajectory`: the
// client holds one chunk of samples, not the file, whatever its length.
//
// The file is the one `cellpath plan --out` writes (client/trajectory_csv.h): a header row
// naming at least t_s and j1_deg … j6_deg, in any order; j*_deg_per_s, j*_deg_per_s2, move
// and line are read when present (all six of a kind), other columns are ignored; blank
// lines and lines starting with '#' are skipped.

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "cellpath/v1/trajectory_service.pb.h"

namespace cellpath::client {

class JointTrajectoryCsvReader {
 public:
  JointTrajectoryCsvReader() = default;
  ~JointTrajectoryCsvReader();
  JointTrajectoryCsvReader(const JointTrajectoryCsvReader&) = delete;
  JointTrajectoryCsvReader& operator=(const JointTrajectoryCsvReader&) = delete;

  /// Opens `path` and reads its header row. False with a message naming the file (and the
  /// line and column of a header without t_s or a joint column).
  bool Open(const std::string& path, std::string* error);

  /// Replaces *chunk by the next samples, at most `max_samples` (≥ 1), in the columns of
  /// v1::JointSampleChunk. False with a message naming the file, the line and the field of
  /// the first bad row, or "no samples" for a file without any. At the end of the file
  /// *chunk has no samples and done() is true.
  bool Read(int max_samples, v1::JointSampleChunk* chunk, std::string* error);

  /// True once the whole file is read.
  bool done() const { return done_; }
  /// Samples read so far.
  std::int64_t samples_read() const { return samples_; }

 private:
  // The next line that is not blank nor a comment, into line_; false at the end of the file.
  bool NextLine();
  // Splits line_ at commas into fields_ (trimmed, each ended by a '\0' written into line_).
  void Split();
  bool Number(int column, double* value, std::string* error) const;
  std::string Where() const;  // "path:line"

  std::FILE* file_ = nullptr;
  std::string path_;
  char* line_ = nullptr;  // the current line (getline's buffer), split in place
  std::size_t capacity_ = 0;
  std::vector<std::pair<char*, char*>> fields_;  // [begin, end) in line_, each ended by '\0'
  std::int64_t line_number_ = 0;
  std::int64_t samples_ = 0;
  bool done_ = false;
  std::map<std::string, int> column_;  // header name → index
  std::vector<std::string> names_;     // index → header name
  int t_column_ = -1, move_column_ = -1, line_column_ = -1;
  int q_column_[6] = {}, v_column_[6] = {}, a_column_[6] = {};
  bool has_v_ = false, has_a_ = false;
};

}  // namespace cellpath::client
