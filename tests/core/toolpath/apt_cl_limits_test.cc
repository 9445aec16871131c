// A CIRCLE whose points would pass the waypoint limit (a TIMES helix is one record) is refused
// before they are made: counted by the allocations the refusal takes.
#include <string>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "core/toolpath/apt_cl.h"
#include "tests/common/allocation_counter.h"

namespace cellpath::core {
namespace {

// CIRCLE records here are NX's: the sense is said, as a file without NX's marks must.
ToolpathReadOptions Nx(ToolpathReadOptions options = {}) {
  if (!options.apt_circle_sense) options.apt_circle_sense = AptCircleSense::kClockwise;
  return options;
}

long AllocationsToParse(const std::string& text, const ToolpathReadOptions& options,
                        absl::StatusCode* code) {
  const long before = cellpath_allocation::allocations.load();
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(text, "big.cls", Nx(options));
  const long after = cellpath_allocation::allocations.load();
  *code = toolpath.status().code();
  return after - before;
}

TEST(AptClLimitsTest, HelixBeyondTheWaypointLimitIsRefusedBeforeItsPointsAreMade) {
  ToolpathReadOptions options;
  options.arc_tolerance = 1e-7;
  // 90 m radius at 0.1 µm: about 67,000 points a turn, 1000 turns.
  const std::string text =
      "UNITS/MM\nGOTO/90000,0,0\nCIRCLE/0,0,0,0,0,1,90000,TIMES,1000\nGOTO/90000,0,-10\n";
  absl::StatusCode code;
  const long allocations = AllocationsToParse(text, options, &code);
  EXPECT_EQ(code, absl::StatusCode::kResourceExhausted);
  absl::StatusOr<Toolpath> toolpath = ParseAptCl(text, "big.cls", Nx(options));
  EXPECT_TRUE(absl::StrContains(toolpath.status().message(),
                                "big.cls:3: the CIRCLE needs more than the limit of 4000000"))
      << toolpath.status().message();
  // The same file refused at the first GOTO's line instead (a bad number): no points made.
  std::string bad = text;
  bad.replace(bad.find("GOTO/90000,0,-10"), 16, "GOTO/90000,0,-x0");
  absl::StatusCode bad_code;
  const long baseline = AllocationsToParse(bad, options, &bad_code);
  EXPECT_EQ(bad_code, absl::StatusCode::kInvalidArgument);
  // Making the 4M points first would grow the waypoints ~20 times and take a vector of
  // points per turn: many more allocations than the refusal's message.
  EXPECT_LE(allocations, baseline + 8) << "baseline " << baseline;
}

}  // namespace
}  // namespace cellpath::core
