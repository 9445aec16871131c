#pragma once
/// The body of the three toolpath targets (pose CSV, G-code, APT CL data): ParseToolpath of the
/// input but its last byte, with the read options that byte picks (ReadOptionsFromByte), then
/// the invariants every parsed toolpath keeps (toolpath.h, toolpath_reader.h).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/toolpath/toolpath.h"
#include "core/toolpath/toolpath_reader.h"
#include "fuzz/fuzz_check.h"

namespace cellpath::fuzz {

/// Read options from one byte, XOR '\n' so that a file's final newline gives the defaults: bit 0
/// inch by default, bit 1 a rapid feed, bit 2 APT CIRCLE counterclockwise, bit 3 APT MSYS
/// applied, bits 4–5 the G-code machine (none; the Haas UMC-750's B/C tables; an A head on a C
/// table; a lone C table), bits 6–7 the arc tolerance (0.01, 0.1, 1, 0.001 mm).
inline core::ToolpathReadOptions ReadOptionsFromByte(std::uint8_t byte) {
  using core::RotaryAxisCarrier;
  using core::Vector3;
  core::ToolpathReadOptions options;
  options.default_length_unit = (byte & 1) ? core::LengthUnit::kIn : core::LengthUnit::kMm;
  if (byte & 2) options.rapid_feed = 0.5;
  options.apt_circle_sense =
      (byte & 4) ? core::AptCircleSense::kCounterclockwise : core::AptCircleSense::kClockwise;
  options.apt_apply_msys = (byte & 8) != 0;
  switch ((byte >> 4) & 3) {
    case 1:
      options.machine =
          core::MachineKinematics{{{'B', RotaryAxisCarrier::kTable, Vector3::UnitY()},
                                   {'C', RotaryAxisCarrier::kTable, Vector3::UnitZ()}}};
      break;
    case 2:
      options.machine =
          core::MachineKinematics{{{'C', RotaryAxisCarrier::kTable, Vector3::UnitZ()},
                                   {'A', RotaryAxisCarrier::kHead, Vector3::UnitX()}}};
      break;
    case 3:
      options.machine =
          core::MachineKinematics{{{'C', RotaryAxisCarrier::kTable, Vector3(0, 0, -1)}}};
      break;
    default:
      break;
  }
  constexpr double kArcTolerances[4] = {0.01e-3, 0.1e-3, 1e-3, 0.001e-3};
  options.arc_tolerance = kArcTolerances[(byte >> 6) & 3];
  // A few lines of loop or arc make as many waypoints as a 4-million-line file; below these
  // limits every input runs in well under libFuzzer's 10 s in the sanitizer build, and the
  // limits themselves are reached and checked (ResourceExhausted) rather than timed out.
  options.max_waypoints = 20'000;
  options.max_gcode_blocks = 100'000;
  return options;
}

/// Parses `data` as `format`; on success checks that there are waypoints, each with a finite
/// tip, a rotation R (so a unit tool axis R·e_z), finite positive feeds, a finite γ, a source
/// line within the text (loops and calls go back to earlier lines), at most
/// options.max_waypoints waypoints, and notes that name a waypoint and a line of the text.
inline void FuzzToolpath(const std::uint8_t* data, std::size_t size, core::ToolpathFormat format) {
  if (size == 0) return;
  const core::ToolpathReadOptions options =
      ReadOptionsFromByte(data[size - 1] ^ std::uint8_t{'\n'});
  const std::string_view text(reinterpret_cast<const char*>(data), size - 1);
  absl::StatusOr<core::Toolpath> toolpath = core::ParseToolpath(text, format, "fuzz", options);
  CheckOutcome(toolpath.status());
  if (!toolpath.ok()) return;
  FUZZ_CHECK(toolpath->source == "fuzz");
  FUZZ_CHECK(toolpath->frame == "base" || toolpath->frame == "workpiece");
  FUZZ_CHECK(!toolpath->waypoints.empty());
  FUZZ_CHECK(!toolpath->feed || Positive(*toolpath->feed));
  FUZZ_CHECK(!toolpath->tolerance || Positive(*toolpath->tolerance));
  FUZZ_CHECK(!toolpath->angular_tolerance || Positive(*toolpath->angular_tolerance));
  const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n')) + 1;
  FUZZ_CHECK(toolpath->waypoints.size() <= options.max_waypoints);
  for (const core::Waypoint& waypoint : toolpath->waypoints) {
    FUZZ_CHECK(waypoint.p.allFinite());
    FUZZ_CHECK(IsRotation(waypoint.R));
    FUZZ_CHECK(std::abs(waypoint.R.col(2).norm() - 1) < 1e-9);
    FUZZ_CHECK(!waypoint.gamma || Finite(*waypoint.gamma));
    FUZZ_CHECK(!waypoint.feed || Positive(*waypoint.feed));
    FUZZ_CHECK(!waypoint.angular_feed || Positive(*waypoint.angular_feed));
    FUZZ_CHECK(waypoint.source_line >= 1 && waypoint.source_line <= lines);
  }
  int previous_note = 0;  // notes are sorted by their waypoint
  for (const core::ToolpathNote& note : toolpath->notes) {
    FUZZ_CHECK(note.waypoint >= previous_note &&
               note.waypoint < static_cast<int>(toolpath->waypoints.size()));
    previous_note = note.waypoint;
    FUZZ_CHECK(note.source_line >= 0 && note.source_line <= lines);
    FUZZ_CHECK(!note.message.empty());
  }
}

}  // namespace cellpath::fuzz
