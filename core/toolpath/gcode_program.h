#pragma once
// G-code program flow: the O-word structure of a program (sub/endsub, call/return, do/while,
// while/endwhile, if/elseif/else/endif, repeat/endrepeat, break/continue; Fanuc O-number
// subprograms with M98/M99) and the run that feeds its blocks to the interpreter; a step of
// the G-code reader (gcode.h documents the language). Not public API.

#include <string>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "core/toolpath/toolpath.h"
#include "core/toolpath/toolpath_reader.h"

namespace cellpath::core::gcode {

/// Reads and runs a G-code program (gcode.h).
absl::StatusOr<Toolpath> RunProgram(absl::string_view text, const std::string& source,
                                    const ToolpathReadOptions& options);

}  // namespace cellpath::core::gcode
