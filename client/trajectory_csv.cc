#include "client/trajectory_csv.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>

#include "absl/strings/str_cat.h"

namespace cellpath::client {

TrajectoryCsvWriter::TrajectoryCsvWriter(const std::string& path) {
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) return;
  std::fputs("t_s", file_);
  for (const char* suffix : {"_deg", "_deg_per_s", "_deg_per_s2"}) {
    for (int j = 1; j <= 6; ++j) std::fprintf(file_, ",j%d%s", j, suffix);
  }
  std::fputs(",x_mm,y_mm,z_mm,i,j,k,qw,qx,qy,qz,feed_mm_per_s,deviation_mm,move,line,blend,flags\n",
             file_);
}

TrajectoryCsvWriter::~TrajectoryCsvWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void TrajectoryCsvWriter::Write(const v1::SampleChunk& chunk) {
  if (!ok()) return;
  for (int i = 0; i < chunk.sample_count(); ++i) {
    std::fprintf(file_, "%.6f", chunk.times_s(i));
    for (const auto* values : {&chunk.joint_positions_deg(), &chunk.joint_velocities_deg_per_s(),
                               &chunk.joint_accelerations_deg_per_s2()}) {
      for (int j = 0; j < 6; ++j) std::fprintf(file_, ",%.9g", (*values)[6 * i + j]);
    }
    const double* p = chunk.tcp_positions_mm().data() + 3 * i;
    const double* axis = chunk.tool_axes().data() + 3 * i;
    const double* q = chunk.tcp_orientations().data() + 4 * i;
    if (std::fprintf(file_,
                     ",%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.6f,%.6g,%d,%d,%d,%u\n",
                     p[0], p[1], p[2], axis[0], axis[1], axis[2], q[0], q[1], q[2], q[3],
                     chunk.feeds_mm_per_s(i), chunk.deviations_mm(i), chunk.moves(i),
                     chunk.source_lines(i), chunk.corner_indices(i), chunk.status_flags(i)) < 0) {
      failed_ = true;
      return;
    }
  }
}

void TrajectoryCsvWriter::WriteFooter(const std::string& text) {
  if (!ok()) return;
  if (std::fprintf(file_, "# %s\n", text.c_str()) < 0) failed_ = true;
}

bool TrajectoryCsvWriter::Close() {
  if (file_ == nullptr) return false;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  return closed && !failed_;
}

namespace {

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  for (char c : line) {
    if (c == ',') {
      fields.push_back(field);
      field.clear();
    } else if (c != '\r') {
      field += c;
    }
  }
  fields.push_back(field);
  for (std::string& f : fields) {
    const size_t begin = f.find_first_not_of(" \t");
    const size_t end = f.find_last_not_of(" \t");
    f = begin == std::string::npos ? "" : f.substr(begin, end - begin + 1);
  }
  return fields;
}

}  // namespace

bool ReadJointTrajectoryCsv(const std::string& path, v1::JointSampleChunk* samples,
                            std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = path + ": file not found";
    return false;
  }
  std::string line;
  int line_number = 0;
  std::map<std::string, int> column;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    const std::vector<std::string> fields = SplitFields(line);
    for (int i = 0; i < static_cast<int>(fields.size()); ++i) column[fields[i]] = i;
    break;
  }
  for (const char* required : {"t_s", "j1_deg", "j2_deg", "j3_deg", "j4_deg", "j5_deg", "j6_deg"}) {
    if (column.count(required) == 0) {
      *error = path + ":" + std::to_string(line_number) + ": the header row has no column '" +
               required + "'";
      return false;
    }
  }
  const auto index = [&](const std::string& name) {
    const auto it = column.find(name);
    return it == column.end() ? -1 : it->second;
  };
  const int t_column = index("t_s");
  int q_column[6], v_column[6], a_column[6];
  bool has_v = true, has_a = true;
  for (int j = 0; j < 6; ++j) {
    const std::string stem = absl::StrCat("j", j + 1);
    q_column[j] = index(stem + "_deg");
    v_column[j] = index(stem + "_deg_per_s");
    a_column[j] = index(stem + "_deg_per_s2");
    has_v = has_v && v_column[j] >= 0;
    has_a = has_a && a_column[j] >= 0;
  }
  const int move_column = index("move"), line_column = index("line");
  const size_t width = column.size();
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    const std::vector<std::string> fields = SplitFields(line);
    if (fields.size() != width) {
      *error = path + ":" + std::to_string(line_number) + ": " + std::to_string(fields.size()) +
               " fields, the header has " + std::to_string(width);
      return false;
    }
    const auto number = [&](int c, double* value) {
      const std::string& text = fields[static_cast<size_t>(c)];
      errno = 0;
      char* end = nullptr;
      *value = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(*value)) {
        for (const auto& [name, i] : column) {
          if (i == c) {
            *error = path + ":" + std::to_string(line_number) + ": field '" + name +
                     "' is not a number: '" + text + "'";
          }
        }
        return false;
      }
      return true;
    };
    double value;
    if (!number(t_column, &value)) return false;
    samples->add_times_s(value);
    for (int j = 0; j < 6; ++j) {
      if (!number(q_column[j], &value)) return false;
      samples->add_joint_positions_deg(value);
    }
    if (has_v) {
      for (int j = 0; j < 6; ++j) {
        if (!number(v_column[j], &value)) return false;
        samples->add_joint_velocities_deg_per_s(value);
      }
    }
    if (has_a) {
      for (int j = 0; j < 6; ++j) {
        if (!number(a_column[j], &value)) return false;
        samples->add_joint_accelerations_deg_per_s2(value);
      }
    }
    if (move_column >= 0) {
      if (!number(move_column, &value)) return false;
      samples->add_moves(static_cast<int>(value));
    }
    if (line_column >= 0) {
      if (!number(line_column, &value)) return false;
      samples->add_source_lines(static_cast<int>(value));
    }
    samples->set_sample_count(samples->sample_count() + 1);
  }
  if (samples->sample_count() == 0) {
    *error = path + ": no samples";
    return false;
  }
  return true;
}

}  // namespace cellpath::client
