// ParseToolpath honours the request's interrupt in every format: a long file stops with the
// interrupt's status instead of being read to its end.

#include "core/toolpath/toolpath_reader.h"

#include <atomic>
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace cellpath::core {
namespace {

// `lines` moves of the same zig-zag in each format.
std::string LongProgram(ToolpathFormat format, int lines) {
  std::string text;
  for (int i = 0; i < lines; ++i) {
    const double x = 500 + (i % 2), y = 0.01 * i, z = 700;
    switch (format) {
      case ToolpathFormat::kPoseCsv:
        absl::StrAppend(&text, x, ",", y, ",", z, ",0,0,0\n");
        break;
      case ToolpathFormat::kGcode:
        absl::StrAppend(&text, "G1 X", x, " Y", y, " Z", z, " F600\n");
        break;
      case ToolpathFormat::kAptCl:
        absl::StrAppend(&text, "GOTO/", x, ",", y, ",", z, ",0.0,0.0,1.0\n");
        break;
    }
  }
  return text;
}

TEST(ToolpathReaderTest, EveryFormatStopsOnceTheInterruptFires) {
  for (ToolpathFormat format :
       {ToolpathFormat::kPoseCsv, ToolpathFormat::kGcode, ToolpathFormat::kAptCl}) {
    SCOPED_TRACE(std::string(ToolpathFormatName(format)));
    const std::string text = LongProgram(format, 5000);
    ToolpathReadOptions options;
    ASSERT_TRUE(ParseToolpath(text, format, "long", options).ok());

    const Interrupt expired(Interrupt::Clock::now());
    options.interrupt = &expired;
    absl::StatusOr<Toolpath> read = ParseToolpath(text, format, "long", options);
    ASSERT_EQ(read.status().code(), absl::StatusCode::kDeadlineExceeded) << read.status();
    EXPECT_TRUE(absl::StrContains(read.status().message(), "reading of the toolpath"))
        << read.status();

    std::atomic<bool> cancelled{true};
    const Interrupt cancel(Interrupt::Clock::time_point::max(), &cancelled);
    options.interrupt = &cancel;
    read = ParseToolpath(text, format, "long", options);
    EXPECT_EQ(read.status().code(), absl::StatusCode::kCancelled) << read.status();

    cancelled = false;
    read = ParseToolpath(text, format, "long", options);
    ASSERT_TRUE(read.ok()) << read.status();
    EXPECT_EQ(read->waypoints.size(), 5000u);
  }
}

}  // namespace
}  // namespace cellpath::core
