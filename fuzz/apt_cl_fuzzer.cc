// libFuzzer target: the apt_cl reader through ParseToolpath (fuzz/toolpath_fuzz.h), then the
// invariants of what apt_cl.h adds: stops and dwells, and notes sorted, in range and bounded.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/toolpath/apt_cl.h"
#include "fuzz/toolpath_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using cellpath::core::StopKind;
  cellpath::fuzz::FuzzToolpath(data, size, cellpath::core::ToolpathFormat::kAptCl);
  if (size == 0) return 0;
  const cellpath::core::ToolpathReadOptions options =
      cellpath::fuzz::ReadOptionsFromByte(data[size - 1] ^ std::uint8_t{'\n'});
  const std::string_view text(reinterpret_cast<const char*>(data), size - 1);
  absl::StatusOr<cellpath::core::Toolpath> toolpath =
      cellpath::core::ParseAptCl(text, "fuzz", options);
  if (!toolpath.ok()) return 0;
  for (const cellpath::core::Waypoint& waypoint : toolpath->waypoints) {
    FUZZ_CHECK(waypoint.dwell >= 0 && cellpath::fuzz::Finite(waypoint.dwell));
    FUZZ_CHECK(waypoint.dwell == 0 || waypoint.stop != StopKind::kNone);
    FUZZ_CHECK(waypoint.axes_from_start == 0);
  }
  // One note per record word (a few dozen words at most), per tool change (65) and the header.
  FUZZ_CHECK(toolpath->notes.size() <= 200);
  int previous = 0;
  for (const cellpath::core::ToolpathNote& note : toolpath->notes) {
    FUZZ_CHECK(note.waypoint >= previous);
    FUZZ_CHECK(note.waypoint < static_cast<int>(toolpath->waypoints.size()));
    FUZZ_CHECK(note.source_line >= 1);
    FUZZ_CHECK(!note.message.empty());
    previous = note.waypoint;
  }
  return 0;
}
