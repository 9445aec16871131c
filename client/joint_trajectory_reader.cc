#include "client/joint_trajectory_reader.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace cellpath::client {

JointTrajectoryCsvReader::~JointTrajectoryCsvReader() {
  if (file_ != nullptr) std::fclose(file_);
  std::free(line_);
}

std::string JointTrajectoryCsvReader::Where() const {
  return absl::StrCat(path_, ":", line_number_);
}

bool JointTrajectoryCsvReader::NextLine() {
  for (;;) {
    const ssize_t length = ::getline(&line_, &capacity_, file_);
    if (length < 0) return false;
    ++line_number_;
    const char* c = line_;
    while (*c == ' ' || *c == '\t' || *c == '\r' || *c == '\n') ++c;
    if (*c == '\0' || line_[0] == '#') continue;
    return true;
  }
}

void JointTrajectoryCsvReader::Split() {
  fields_.clear();
  char* begin = line_;
  for (char* c = line_;; ++c) {
    if (*c != ',' && *c != '\0' && *c != '\n') continue;
    const bool last = *c != ',';
    char* first = begin;
    char* end = c;
    while (first < end && (*first == ' ' || *first == '\t')) ++first;
    while (end > first && (end[-1] == ' ' || end[-1] == '\t' || end[-1] == '\r')) --end;
    *end = '\0';  // at or before c
    fields_.emplace_back(first, end);
    if (last) return;
    begin = c + 1;
  }
}

bool JointTrajectoryCsvReader::Open(const std::string& path, std::string* error) {
  path_ = path;
  file_ = std::fopen(path.c_str(), "rb");
  if (file_ == nullptr) {
    *error = path + ": file not found";
    return false;
  }
  if (NextLine()) {
    Split();
    for (int i = 0; i < static_cast<int>(fields_.size()); ++i) {
      names_.emplace_back(fields_[i].first);
      column_[names_.back()] = i;
    }
  }
  for (const char* required : {"t_s", "j1_deg", "j2_deg", "j3_deg", "j4_deg", "j5_deg", "j6_deg"}) {
    if (column_.count(required) == 0) {
      *error = Where() + ": the header row has no column '" + required + "'";
      return false;
    }
  }
  const auto index = [&](const std::string& name) {
    const auto it = column_.find(name);
    return it == column_.end() ? -1 : it->second;
  };
  t_column_ = index("t_s");
  has_v_ = has_a_ = true;
  for (int j = 0; j < 6; ++j) {
    const std::string stem = absl::StrCat("j", j + 1);
    q_column_[j] = index(stem + "_deg");
    v_column_[j] = index(stem + "_deg_per_s");
    a_column_[j] = index(stem + "_deg_per_s2");
    has_v_ = has_v_ && v_column_[j] >= 0;
    has_a_ = has_a_ && a_column_[j] >= 0;
  }
  move_column_ = index("move");
  line_column_ = index("line");
  return true;
}

bool JointTrajectoryCsvReader::Number(int column, double* value, std::string* error) const {
  const auto& [begin, end] = fields_[static_cast<size_t>(column)];
  errno = 0;
  char* stop = nullptr;
  *value = std::strtod(begin, &stop);
  if (begin == end || stop != end || errno == ERANGE || !std::isfinite(*value)) {
    *error = Where() + ": field '" + names_[static_cast<size_t>(column)] + "' is not a number: '" +
             std::string(begin, end) + "'";
    return false;
  }
  return true;
}

bool JointTrajectoryCsvReader::Read(int max_samples, v1::JointSampleChunk* chunk,
                                    std::string* error) {
  chunk->Clear();
  if (done_) return true;
  const int n_max = std::max(1, max_samples);
  // Reserved once per chunk: the columns reach their final size without regrowing.
  chunk->mutable_times_s()->Reserve(n_max);
  chunk->mutable_joint_positions_deg()->Reserve(6 * n_max);
  if (has_v_) chunk->mutable_joint_velocities_deg_per_s()->Reserve(6 * n_max);
  if (has_a_) chunk->mutable_joint_accelerations_deg_per_s2()->Reserve(6 * n_max);
  int n = 0;
  while (n < n_max) {
    if (!NextLine()) {
      done_ = true;
      break;
    }
    Split();
    if (fields_.size() != names_.size()) {
      *error = Where() + ": " + std::to_string(fields_.size()) + " fields, the header has " +
               std::to_string(names_.size());
      return false;
    }
    double value;
    if (!Number(t_column_, &value, error)) return false;
    chunk->add_times_s(value);
    for (int j = 0; j < 6; ++j) {
      if (!Number(q_column_[j], &value, error)) return false;
      chunk->add_joint_positions_deg(value);
    }
    if (has_v_) {
      for (int j = 0; j < 6; ++j) {
        if (!Number(v_column_[j], &value, error)) return false;
        chunk->add_joint_velocities_deg_per_s(value);
      }
    }
    if (has_a_) {
      for (int j = 0; j < 6; ++j) {
        if (!Number(a_column_[j], &value, error)) return false;
        chunk->add_joint_accelerations_deg_per_s2(value);
      }
    }
    if (move_column_ >= 0) {
      if (!Number(move_column_, &value, error)) return false;
      chunk->add_moves(static_cast<int>(value));
    }
    if (line_column_ >= 0) {
      if (!Number(line_column_, &value, error)) return false;
      chunk->add_source_lines(static_cast<int>(value));
    }
    ++n;
  }
  chunk->set_sample_count(n);
  samples_ += n;
  if (done_ && samples_ == 0) {
    *error = path_ + ": no samples";
    return false;
  }
  return true;
}

}  // namespace cellpath::client
