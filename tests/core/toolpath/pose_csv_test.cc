#include "core/toolpath/pose_csv.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "absl/strings/match.h"

namespace cellpath::core {
namespace {

// Whether `text` contains `part`, printing both when not.
::testing::AssertionResult Contains(absl::string_view text, absl::string_view part) {
  if (absl::StrContains(text, part)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

constexpr double kDeg = std::numbers::pi / 180.0;

// A pose as printed in the paper: mm and degrees.
struct PaperPose {
  double x, y, z, alpha, beta, gamma;
};

std::string PaperDir() { return std::string(CELLPATH_SOURCE_DIR) + "/cells/paper/toolpaths/"; }

// Checks a waypoint against a printed pose: position in m, the rotation Rx(α)Ry(β)Rz(γ)
// built here from Eigen's AngleAxis, and the tool axis of the paper's Eq. 1.
void ExpectPose(const Waypoint& waypoint, const PaperPose& pose) {
  EXPECT_NEAR(waypoint.p.x(), pose.x * 1e-3, 1e-12);
  EXPECT_NEAR(waypoint.p.y(), pose.y * 1e-3, 1e-12);
  EXPECT_NEAR(waypoint.p.z(), pose.z * 1e-3, 1e-12);
  const double a = pose.alpha * kDeg, b = pose.beta * kDeg, g = pose.gamma * kDeg;
  const Matrix3 R =
      (Eigen::AngleAxisd(a, Vector3::UnitX()) * Eigen::AngleAxisd(b, Vector3::UnitY()) *
       Eigen::AngleAxisd(g, Vector3::UnitZ()))
          .toRotationMatrix();
  EXPECT_LT((waypoint.R - R).norm(), 1e-12);
  const Vector3 O(std::sin(b), -std::sin(a) * std::cos(b), std::cos(a) * std::cos(b));
  EXPECT_LT((waypoint.R * Vector3::UnitZ() - O).norm(), 1e-12);
  ASSERT_TRUE(waypoint.gamma.has_value());
  EXPECT_NEAR(*waypoint.gamma, g, 1e-15);
}

void ExpectTable(const Toolpath& toolpath, const std::vector<PaperPose>& poses,
                 int first_pose_line) {
  ASSERT_EQ(toolpath.waypoints.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    SCOPED_TRACE(i);
    ExpectPose(toolpath.waypoints[i], poses[i]);
    EXPECT_EQ(toolpath.waypoints[i].source_line, first_pose_line + static_cast<int>(i));
    EXPECT_FALSE(toolpath.waypoints[i].feed.has_value());
  }
  EXPECT_EQ(toolpath.frame, "base");
}

TEST(PoseCsvTest, Table1ParsesToThePapersNumbers) {
  absl::StatusOr<Toolpath> toolpath = ReadPoseCsv(PaperDir() + "table1.csv");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_EQ(toolpath->source, "table1.csv");
  ExpectTable(*toolpath, {{550, 30, 700, 30, -25, -10}, {590, 10, 710, -20, -30, -5}}, 9);
  ASSERT_TRUE(toolpath->feed.has_value());
  EXPECT_DOUBLE_EQ(*toolpath->feed, 0.100);
  ASSERT_TRUE(toolpath->tolerance.has_value());
  EXPECT_DOUBLE_EQ(*toolpath->tolerance, 0.002);
  EXPECT_FALSE(toolpath->angular_tolerance.has_value());
}

TEST(PoseCsvTest, Table2ParsesToThePapersNumbers) {
  absl::StatusOr<Toolpath> acute = ReadPoseCsv(PaperDir() + "table2a.csv");
  ASSERT_TRUE(acute.ok()) << acute.status();
  ExpectTable(*acute,
              {{570.0, 20.0, 710.0, 5, -25, -5},
               {590.0, 20.0, 710.0, 5, -25, -5},
               {572.7, 30.0, 710.0, 5, -25, -5}},
              8);
  EXPECT_DOUBLE_EQ(acute->feed.value_or(0), 0.100);
  EXPECT_DOUBLE_EQ(acute->tolerance.value_or(0), 0.002);

  absl::StatusOr<Toolpath> obtuse = ReadPoseCsv(PaperDir() + "table2b.csv");
  ASSERT_TRUE(obtuse.ok()) << obtuse.status();
  ExpectTable(*obtuse,
              {{570.0, 20.0, 710.0, 5, -25, -5},
               {590.0, 20.0, 710.0, 5, -25, -5},
               {604.1, 34.1, 710.0, 5, -25, -5}},
              8);
  EXPECT_DOUBLE_EQ(obtuse->feed.value_or(0), 0.100);
  EXPECT_DOUBLE_EQ(obtuse->tolerance.value_or(0), 0.002);
}

TEST(PoseCsvTest, Table3ParsesToThePapersNumbers) {
  absl::StatusOr<Toolpath> toolpath = ReadPoseCsv(PaperDir() + "table3.csv");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ExpectTable(*toolpath,
              {{550.0, 10.0, 700.0, 5, -25, 10},
               {590.0, 10.0, 704.0, 5, -45, 10},
               {590.0, 26.0, 708.0, 15, -45, 15},
               {582.0, 42.0, 708.0, 25, -40, 15},
               {570.0, 30.0, 708.0, 20, -35, 15},
               {558.0, 42.0, 704.0, 25, -30, 15},
               {550.0, 26.0, 700.0, 15, -25, 15},
               {550.0, 10.0, 700.0, 5, -25, 10}},
              8);
  EXPECT_DOUBLE_EQ(toolpath->feed.value_or(0), 0.080);
  EXPECT_DOUBLE_EQ(toolpath->tolerance.value_or(0), 0.0005);
}

TEST(PoseCsvTest, ParsesWithoutHeader) {
  absl::StatusOr<Toolpath> toolpath =
      ParsePoseCsv("550, 30, 700, 30, -25, -10\n\n  590 ,10,\t710,-20,-30,-5  \n", "p.csv");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_EQ(toolpath->source, "p.csv");
  ASSERT_EQ(toolpath->waypoints.size(), 2u);
  ExpectPose(toolpath->waypoints[0], {550, 30, 700, 30, -25, -10});
  ExpectPose(toolpath->waypoints[1], {590, 10, 710, -20, -30, -5});
  EXPECT_EQ(toolpath->waypoints[0].source_line, 1);
  EXPECT_EQ(toolpath->waypoints[1].source_line, 3);
  EXPECT_FALSE(toolpath->feed.has_value());
  EXPECT_FALSE(toolpath->tolerance.has_value());
  EXPECT_EQ(toolpath->frame, "base");
}

TEST(PoseCsvTest, HeaderAndNoHeaderGiveTheSamePoses) {
  const std::string rows = "1.5,-2,3e2,+10,-20.25,0.5\n4,5,6,7,8,9\n";
  absl::StatusOr<Toolpath> plain = ParsePoseCsv(rows, "a.csv");
  absl::StatusOr<Toolpath> headed =
      ParsePoseCsv("x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\n" + rows, "b.csv");
  ASSERT_TRUE(plain.ok()) << plain.status();
  ASSERT_TRUE(headed.ok()) << headed.status();
  ASSERT_EQ(plain->waypoints.size(), 2u);
  ASSERT_EQ(headed->waypoints.size(), 2u);
  ExpectPose(plain->waypoints[0], {1.5, -2, 300, 10, -20.25, 0.5});
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(plain->waypoints[i].p, headed->waypoints[i].p);
    EXPECT_EQ(plain->waypoints[i].R, headed->waypoints[i].R);
    EXPECT_EQ(plain->waypoints[i].source_line + 1, headed->waypoints[i].source_line);
  }
}

TEST(PoseCsvTest, ReorderedColumnsWithFeed) {
  absl::StatusOr<Toolpath> toolpath = ParsePoseCsv(
      "gamma_deg, feed_mm_per_s, z_mm, beta_deg, y_mm, alpha_deg, x_mm\n"
      "-10, , 700, -25, 30, 30, 550\n"
      "-5, 50, 710, -30, 10, -20, 590\n",
      "r.csv");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 2u);
  ExpectPose(toolpath->waypoints[0], {550, 30, 700, 30, -25, -10});
  ExpectPose(toolpath->waypoints[1], {590, 10, 710, -20, -30, -5});
  EXPECT_FALSE(toolpath->waypoints[0].feed.has_value());
  ASSERT_TRUE(toolpath->waypoints[1].feed.has_value());
  EXPECT_DOUBLE_EQ(*toolpath->waypoints[1].feed, 0.050);
}

TEST(PoseCsvTest, SeventhColumnIsTheFeedInMmPerSecond) {
  absl::StatusOr<Toolpath> toolpath =
      ParsePoseCsv("0,0,0,0,0,0\n10,0,0,0,0,0,80\n20,0,0,0,0,0,\n", "f.csv");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  ASSERT_EQ(toolpath->waypoints.size(), 3u);
  EXPECT_FALSE(toolpath->waypoints[0].feed.has_value());
  EXPECT_DOUBLE_EQ(toolpath->waypoints[1].feed.value_or(0), 0.080);
  EXPECT_FALSE(toolpath->waypoints[2].feed.has_value());
}

TEST(PoseCsvTest, DirectivesConvertToSi) {
  absl::StatusOr<Toolpath> toolpath = ParsePoseCsv(
      "#feed_mm_per_s:80\n"
      "#  tolerance_mm :  0.5\n"
      "# angular_tolerance_deg: 0.25\n"
      "# frame: workpiece\n"
      "# A free-text comment: with a colon later on.\n"
      "0,0,0,0,0,0\n",
      "d.csv");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_DOUBLE_EQ(toolpath->feed.value_or(0), 0.080);
  EXPECT_DOUBLE_EQ(toolpath->tolerance.value_or(0), 0.0005);
  EXPECT_DOUBLE_EQ(toolpath->angular_tolerance.value_or(0), 0.25 * kDeg);
  EXPECT_EQ(toolpath->frame, "workpiece");
}

TEST(PoseCsvTest, CrlfBomAndTrailingLineWithoutNewline) {
  absl::StatusOr<Toolpath> toolpath = ParsePoseCsv(
      "\xEF\xBB\xBF# feed_mm_per_s: 100\r\n"
      "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\r\n"
      "\r\n"
      "570.0,20.0,710.0,5,-25,-5\r\n"
      "590.0,20.0,710.0,5,-25,-5",
      "crlf.csv");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  EXPECT_DOUBLE_EQ(toolpath->feed.value_or(0), 0.1);
  ASSERT_EQ(toolpath->waypoints.size(), 2u);
  ExpectPose(toolpath->waypoints[0], {570.0, 20.0, 710.0, 5, -25, -5});
  ExpectPose(toolpath->waypoints[1], {590.0, 20.0, 710.0, 5, -25, -5});
  EXPECT_EQ(toolpath->waypoints[0].source_line, 4);
  EXPECT_EQ(toolpath->waypoints[1].source_line, 5);
}

struct ErrorCase {
  const char* name;
  const char* text;
  absl::StatusCode code;
  const char* message;
};

// Names the case in test listings (ctest shows the parameter).
void PrintTo(const ErrorCase& c, std::ostream* os) { *os << c.name; }

class PoseCsvErrorTest : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(PoseCsvErrorTest, FailsWithCodeAndMessage) {
  const ErrorCase& c = GetParam();
  absl::StatusOr<Toolpath> toolpath = ParsePoseCsv(c.text, "table3.csv");
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), c.code) << toolpath.status();
  EXPECT_TRUE(Contains(toolpath.status().message(), c.message));
}

constexpr auto kInvalid = absl::StatusCode::kInvalidArgument;

INSTANTIATE_TEST_SUITE_P(
    Errors, PoseCsvErrorTest,
    ::testing::Values(
        ErrorCase{"NotANumber", "#\n1,2,3,4,5,6\n\n\n1,2,3,4,abc,6\n", kInvalid,
                  "table3.csv:5: field 'beta_deg' is not a number: 'abc'"},
        ErrorCase{"NotANumberWithHeader",
                  "beta_deg,x_mm,y_mm,z_mm,alpha_deg,gamma_deg\n1,2,3,4,5,6x\n", kInvalid,
                  "table3.csv:2: field 'gamma_deg' is not a number: '6x'"},
        ErrorCase{"TrailingGarbageInNumber", "1,2,3,4,5,6 7\n", kInvalid,
                  "table3.csv:1: field 'gamma_deg' is not a number: '6 7'"},
        ErrorCase{"FiveColumns", "1,2,3,4,5,6\n1,2,3,4,5,6\n1,2,3,4,5\n", kInvalid,
                  "table3.csv:3: expected 6 or 7 columns, got 5"},
        ErrorCase{"EightColumns", "1,2,3,4,5,6,7,8\n", kInvalid,
                  "table3.csv:1: expected 6 or 7 columns, got 8"},
        ErrorCase{"HeaderColumnCount",
                  "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\n1,2,3,4,5,6,7\n", kInvalid,
                  "table3.csv:2: expected 6 columns as in the header on line 1, got 7"},
        ErrorCase{"EmptyField", "1,2,,4,5,6\n", kInvalid, "table3.csv:1: field 'z_mm' is empty"},
        ErrorCase{"Nan", "1,2,3,nan,5,6\n", kInvalid,
                  "table3.csv:1: field 'alpha_deg' must be finite, got 'nan'"},
        ErrorCase{"Inf", "1,2,3,4,5,6\n-inf,2,3,4,5,6\n", kInvalid,
                  "table3.csv:2: field 'x_mm' must be finite, got '-inf'"},
        ErrorCase{"OutOfRange", "1,1e999,3,4,5,6\n", kInvalid,
                  "table3.csv:1: field 'y_mm' is out of range: '1e999'"},
        ErrorCase{"NegativeFeed", "1,2,3,4,5,6\n1,2,3,4,5,6,-5\n", kInvalid,
                  "table3.csv:2: feed_mm_per_s must be > 0, got -5"},
        // Issue 10: every number within its range (core/common/input_ranges.h).
        ErrorCase{"HugeCoordinate", "1,2,3,4,5,6\n1e300,2,3,4,5,6\n", kInvalid,
                  "table3.csv:2: x_mm must be within ±100000 mm, got 1e+300"},
        ErrorCase{"CoordinateJustPastTheRange", "1,2,3,4,5,6\n1,2,-100000.001,4,5,6\n", kInvalid,
                  "table3.csv:2: z_mm must be within ±100000 mm, got -100000.001"},
        ErrorCase{"DenormalCoordinate", "1,4.9e-324,3,4,5,6\n", kInvalid,
                  "table3.csv:1: y_mm must not be a denormal number"},
        ErrorCase{"HugeAngle", "1,2,3,4,1e20,6\n", kInvalid,
                  "table3.csv:1: beta_deg must be within ±36000 deg, got 1e+20"},
        ErrorCase{"TinyFeed", "1,2,3,4,5,6\n1,2,3,4,5,6,1e-300\n", kInvalid,
                  "table3.csv:2: feed_mm_per_s must be within [0.001, 100000] mm/s, got 1e-300"},
        ErrorCase{"HugeFeedDirective", "# feed_mm_per_s: 1e9\n1,2,3,4,5,6\n", kInvalid,
                  "table3.csv:1: feed_mm_per_s must be within"},
        ErrorCase{"DenormalAngularTolerance", "# angular_tolerance_deg: 1e-310\n1,2,3,4,5,6\n",
                  kInvalid, "table3.csv:1: angular_tolerance_deg must not be a denormal number"},
        ErrorCase{"HugeTolerance", "# tolerance_mm: 2000\n1,2,3,4,5,6\n", kInvalid,
                  "table3.csv:1: tolerance_mm must be within [0.0001, 1000] mm, got 2000"},
        ErrorCase{"ZeroFeed", "1,2,3,4,5,6,0\n", kInvalid,
                  "table3.csv:1: feed_mm_per_s must be > 0, got 0"},
        ErrorCase{"NanFeed", "1,2,3,4,5,6,nan\n", kInvalid,
                  "table3.csv:1: field 'feed_mm_per_s' must be finite, got 'nan'"},
        ErrorCase{"FeedDirectiveNegative", "# feed_mm_per_s: -5\n1,2,3,4,5,6\n", kInvalid,
                  "table3.csv:1: feed_mm_per_s must be > 0, got -5"},
        ErrorCase{"FeedDirectiveNotANumber", "# feed_mm_per_s: 80 mm/s\n1,2,3,4,5,6\n", kInvalid,
                  "table3.csv:1: field 'feed_mm_per_s' is not a number: '80 mm/s'"},
        ErrorCase{"ToleranceZero", "\n# tolerance_mm: 0\n1,2,3,4,5,6\n", kInvalid,
                  "table3.csv:2: tolerance_mm must be > 0, got 0"},
        ErrorCase{"ToleranceNegative", "# tolerance_mm: -0.5\n1,2,3,4,5,6\n", kInvalid,
                  "table3.csv:1: tolerance_mm must be > 0, got -0.5"},
        ErrorCase{"ToleranceMissingValue", "# tolerance_mm:\n1,2,3,4,5,6\n", kInvalid,
                  "table3.csv:1: field 'tolerance_mm' is not a number: ''"},
        ErrorCase{"AngularToleranceNegative", "# angular_tolerance_deg: -1\n1,2,3,4,5,6\n",
                  kInvalid, "table3.csv:1: angular_tolerance_deg must be > 0, got -1"},
        ErrorCase{"UnknownDirective", "1,2,3,4,5,6\n# feedrate: 80\n", kInvalid,
                  "table3.csv:2: unknown directive 'feedrate'"},
        ErrorCase{"DuplicateDirective", "# tolerance_mm: 1\n# tolerance_mm: 2\n1,2,3,4,5,6\n",
                  kInvalid, "table3.csv:2: directive 'tolerance_mm' given twice (first on line 1)"},
        ErrorCase{"BadFrame", "# frame: world\n1,2,3,4,5,6\n", kInvalid,
                  "table3.csv:1: frame must be 'base' or 'workpiece', got 'world'"},
        ErrorCase{"UnknownColumn", "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma\n1,2,3,4,5,6\n",
                  kInvalid, "table3.csv:1: unknown column 'gamma'"},
        ErrorCase{"DuplicateColumn", "x_mm,y_mm,z_mm,alpha_deg,beta_deg,x_mm\n1,2,3,4,5,6\n",
                  kInvalid, "table3.csv:1: column 'x_mm' appears twice (columns 1 and 6)"},
        ErrorCase{"HeaderLacksColumn", "x_mm,y_mm,z_mm,alpha_deg,beta_deg\n1,2,3,4,5\n", kInvalid,
                  "table3.csv:1: the header lacks column 'gamma_deg'"},
        ErrorCase{"SecondHeader",
                  "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\n"
                  "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\n1,2,3,4,5,6\n",
                  kInvalid, "table3.csv:2: a second header row (the header is on line 1)"},
        ErrorCase{"HeaderAfterPoses", "1,2,3,4,5,6\nx_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\n",
                  kInvalid,
                  "table3.csv:2: the header row must come before the first pose (line 1)"},
        ErrorCase{"Empty", "", kInvalid, "table3.csv: has no poses"},
        ErrorCase{"OnlyComments", "# feed_mm_per_s: 80\n\n# nothing\r\n", kInvalid,
                  "table3.csv: has no poses"},
        ErrorCase{"OnlyHeader", "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\n", kInvalid,
                  "table3.csv: has no poses"},
        ErrorCase{"SemicolonDelimiter", "1;2;3;4;5;6\n", kInvalid,
                  "table3.csv:1: expected 6 or 7 columns, got 1"},
        ErrorCase{"BinaryBytesAreEscaped", "1,2,3,4,5,\x01\xff\n", kInvalid,
                  "table3.csv:1: field 'gamma_deg' is not a number: '\\x01\\xff'"}),
    [](const ::testing::TestParamInfo<ErrorCase>& param) { return std::string(param.param.name); });

TEST(PoseCsvTest, NulByteIsAnError) {
  const std::string text("1,2,3,4,5,6\n1,2,3,\0,5,6\n", 24);
  absl::StatusOr<Toolpath> toolpath = ParsePoseCsv(text, "nul.csv");
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(toolpath.status().message(),
                       "nul.csv:2: field 'alpha_deg' is not a number: '\\x00'"));
}

TEST(PoseCsvTest, OverlongLineIsAnError) {
  const std::string text = "1,2,3,4,5,6\n" + std::string(kMaxPoseCsvLineBytes + 1, '7') + "\n";
  absl::StatusOr<Toolpath> toolpath = ParsePoseCsv(text, "long.csv");
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(toolpath.status().message(), "long.csv:2: line is 4097 bytes long"));
}

TEST(PoseCsvTest, TooManyLinesIsResourceExhausted) {
  const std::string text = "1,2,3,4,5,6\n" + std::string(kMaxPoseCsvLines, '\n');
  absl::StatusOr<Toolpath> toolpath = ParsePoseCsv(text, "many.csv");
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(Contains(toolpath.status().message(), "many.csv: has more than"));
  // Exactly at the limit is fine.
  const std::string at_limit = "1,2,3,4,5,6\n" + std::string(kMaxPoseCsvLines - 1, '\n');
  EXPECT_TRUE(ParsePoseCsv(at_limit, "many.csv").ok());
}

TEST(PoseCsvTest, TooLargeTextIsResourceExhausted) {
  std::string text(kMaxPoseCsvBytes + 1, '\n');
  text.replace(0, 12, "1,2,3,4,5,6\n");
  absl::StatusOr<Toolpath> toolpath = ParsePoseCsv(text, "big.csv");
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(Contains(toolpath.status().message(), "big.csv: is 67108865 bytes"));
}

// Random bytes and random corruptions of a valid file: an error or a result, never a crash;
// and an error is always InvalidArgument with the file name and a line number.
TEST(PoseCsvTest, GarbageBytesNeverCrash) {
  std::mt19937 random(20240611);
  std::uniform_int_distribution<int> byte(0, 255);
  int failures = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::string text(static_cast<std::size_t>(random() % 2000), '\0');
    for (char& c : text) c = static_cast<char>(byte(random));
    if (trial % 3 == 0) text.insert(0, "x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg\n");
    absl::StatusOr<Toolpath> toolpath = ParsePoseCsv(text, "garbage.csv");
    if (toolpath.ok()) continue;
    ++failures;
    EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kInvalidArgument) << toolpath.status();
    EXPECT_TRUE(Contains(toolpath.status().message(), "garbage.csv:"));
  }
  EXPECT_EQ(failures, 300);

  std::ifstream in(PaperDir() + "table3.csv", std::ios::binary);
  std::ostringstream contents;
  contents << in.rdbuf();
  const std::string valid = contents.str();
  ASSERT_FALSE(valid.empty());
  for (int trial = 0; trial < 2000; ++trial) {
    std::string text = valid;
    const int edits = 1 + static_cast<int>(random() % 4);
    for (int e = 0; e < edits; ++e) {
      text[random() % text.size()] = static_cast<char>(byte(random));
    }
    absl::StatusOr<Toolpath> toolpath = ParsePoseCsv(text, "mutated.csv");
    if (toolpath.ok()) {
      for (const Waypoint& waypoint : toolpath->waypoints) {
        EXPECT_TRUE(waypoint.p.allFinite());
        EXPECT_TRUE(waypoint.R.allFinite());
      }
    } else {
      EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kInvalidArgument);
    }
  }
}

class PoseCsvFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = std::filesystem::temp_directory_path() /
                 ("cellpath_pose_csv_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  std::string Write(const std::string& name, const std::string& text) {
    const std::filesystem::path path = directory_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path.string();
  }

  std::filesystem::path directory_;
};

TEST_F(PoseCsvFileTest, ReadsAFileAndNamesItByFileName) {
  const std::string path = Write("mine.csv", "1,2,3,4,5,6\n1,2,3,4,5,x\n");
  absl::StatusOr<Toolpath> toolpath = ReadPoseCsv(path);
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().message(), "mine.csv:2: field 'gamma_deg' is not a number: 'x'");

  absl::StatusOr<Toolpath> good = ReadPoseCsv(Write("good.csv", "1,2,3,4,5,6\n"));
  ASSERT_TRUE(good.ok()) << good.status();
  EXPECT_EQ(good->source, "good.csv");
  ASSERT_EQ(good->waypoints.size(), 1u);
}

TEST_F(PoseCsvFileTest, MissingFileIsNotFound) {
  absl::StatusOr<Toolpath> toolpath = ReadPoseCsv((directory_ / "absent.csv").string());
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(Contains(toolpath.status().message(), "absent.csv"));
}

TEST_F(PoseCsvFileTest, DirectoryIsInvalidArgument) {
  absl::StatusOr<Toolpath> toolpath = ReadPoseCsv(directory_.string());
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(toolpath.status().message(), "is not a regular file"));
}

TEST_F(PoseCsvFileTest, FileAbove64MiBIsResourceExhausted) {
  const std::string path = Write("huge.csv", "1,2,3,4,5,6\n");
  std::filesystem::resize_file(path, kMaxPoseCsvBytes + 1);  // sparse: no 64 MiB written
  absl::StatusOr<Toolpath> toolpath = ReadPoseCsv(path);
  ASSERT_FALSE(toolpath.ok());
  EXPECT_EQ(toolpath.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(Contains(toolpath.status().message(), "huge.csv: is 67108865 bytes"));
}

}  // namespace
}  // namespace cellpath::core
