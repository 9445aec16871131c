// `cellpath validate --trajectory` reads its file a chunk at a time
// (client/joint_trajectory_reader.h): the chunks together are what a read of the whole file
// gives (ReadJointTrajectoryCsv), for any chunk size, and a bad row anywhere, even far past
// the first chunk, is refused naming the file, the line and the field.

#include "client/joint_trajectory_reader.h"

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "client/trajectory_csv.h"

namespace cellpath::client {
namespace {

namespace fs = std::filesystem;

class TempFile {
 public:
  explicit TempFile(const std::string& text) {
    std::random_device device;
    path_ =
        (fs::temp_directory_path() / ("cellpath_reader_test_" + std::to_string(device()) + ".csv"))
            .string();
    std::ofstream(path_) << text;
  }
  ~TempFile() { fs::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// A seeded random trajectory CSV with columns in an unusual order, comments, blank lines,
// CRLF line ends and spaces, `rows` rows.
std::string RandomCsv(int rows, bool velocities) {
  std::mt19937 random(77);
  std::uniform_real_distribution<double> value(-170, 170);
  std::string text = "# a comment\n\nmove, j3_deg,j1_deg,j2_deg,t_s,j4_deg,j5_deg,j6_deg,extra";
  if (velocities) {
    for (int j = 1; j <= 6; ++j) {
      text += ",j";
      text += std::to_string(j);
      text += "_deg_per_s";
    }
  }
  text += ",line\r\n";
  for (int i = 0; i < rows; ++i) {
    if (i % 97 == 5) text += "# comment between rows\n\n";
    text += std::to_string(i / 10);
    text += ", ";
    for (int c = 0; c < 7; ++c) {
      text += c == 3 ? std::to_string(0.004 * i) : std::to_string(value(random));
      text += ",";
    }
    text += "x";
    if (velocities) {
      for (int j = 0; j < 6; ++j) {
        text += ",";
        text += std::to_string(value(random));
      }
    }
    text += ",";
    text += std::to_string(i + 3);
    text += i % 2 ? "\r\n" : "\n";
  }
  return text;
}

TEST(JointTrajectoryReaderTest, ChunksTogetherEqualTheWholeFile) {
  for (bool velocities : {false, true}) {
    const TempFile file(RandomCsv(2500, velocities));
    v1::JointSampleChunk whole;
    std::string error;
    ASSERT_TRUE(ReadJointTrajectoryCsv(file.path(), &whole, &error)) << error;
    ASSERT_EQ(whole.sample_count(), 2500);
    for (int chunk_size : {1, 7, 1000, 5000}) {
      JointTrajectoryCsvReader reader;
      ASSERT_TRUE(reader.Open(file.path(), &error)) << error;
      v1::JointSampleChunk all, chunk;
      int chunks = 0;
      while (!reader.done()) {
        ASSERT_TRUE(reader.Read(chunk_size, &chunk, &error)) << error;
        EXPECT_LE(chunk.sample_count(), chunk_size);
        if (chunk.sample_count() == 0) continue;
        ++chunks;
        all.set_sample_count(all.sample_count() + chunk.sample_count());
        all.mutable_times_s()->MergeFrom(chunk.times_s());
        all.mutable_joint_positions_deg()->MergeFrom(chunk.joint_positions_deg());
        all.mutable_joint_velocities_deg_per_s()->MergeFrom(chunk.joint_velocities_deg_per_s());
        all.mutable_moves()->MergeFrom(chunk.moves());
        all.mutable_source_lines()->MergeFrom(chunk.source_lines());
      }
      EXPECT_EQ(chunks, (2500 + chunk_size - 1) / chunk_size);
      EXPECT_EQ(reader.samples_read(), 2500);
      EXPECT_EQ(all.SerializeAsString(), whole.SerializeAsString()) << "chunk " << chunk_size;
    }
  }
}

TEST(JointTrajectoryReaderTest, ABadRowFarIntoTheFileIsRefusedNamingFileLineAndField) {
  std::string text = RandomCsv(5000, false);
  // Row 4321's j2_deg (the fourth field) becomes a word; find that row's line.
  std::size_t at = 0;
  int line = 0;
  for (int seen = -1; seen < 4321;) {
    const std::size_t end = text.find('\n', at);
    ++line;
    const std::string row = text.substr(at, end - at);
    if (line > 3 && !row.empty() && row[0] != '#' && row != "\r") ++seen;
    if (seen == 4321) {
      std::size_t field = at;
      for (int comma = 0; comma < 3; ++comma) field = text.find(',', field) + 1;
      text.replace(field, text.find(',', field) - field, "oops");
      break;
    }
    at = end + 1;
  }
  const TempFile file(text);
  JointTrajectoryCsvReader reader;
  std::string error;
  ASSERT_TRUE(reader.Open(file.path(), &error)) << error;
  v1::JointSampleChunk chunk;
  bool failed = false;
  while (!reader.done() && !failed) failed = !reader.Read(1000, &chunk, &error);
  ASSERT_TRUE(failed);
  EXPECT_EQ(error,
            file.path() + ":" + std::to_string(line) + ": field 'j2_deg' is not a number: 'oops'");
  EXPECT_EQ(reader.samples_read(), 4000);  // the chunks before it were handed out

  const TempFile empty("t_s,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg\n# nothing\n");
  JointTrajectoryCsvReader none;
  ASSERT_TRUE(none.Open(empty.path(), &error)) << error;
  EXPECT_FALSE(none.Read(1000, &chunk, &error));
  EXPECT_EQ(error, empty.path() + ": no samples");

  const TempFile no_joint("t_s,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg\n0,1,2,3,4,5\n");
  JointTrajectoryCsvReader header;
  EXPECT_FALSE(header.Open(no_joint.path(), &error));
  EXPECT_EQ(error, no_joint.path() + ":1: the header row has no column 'j6_deg'");

  const TempFile short_row("t_s,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg\n0,1,2,3,4,5\n");
  JointTrajectoryCsvReader rows;
  ASSERT_TRUE(rows.Open(short_row.path(), &error)) << error;
  EXPECT_FALSE(rows.Read(1000, &chunk, &error));
  EXPECT_EQ(error, short_row.path() + ":2: 6 fields, the header has 7");
}

}  // namespace
}  // namespace cellpath::client
