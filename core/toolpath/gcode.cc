#include "core/toolpath/gcode.h"

#include "core/toolpath/gcode_program.h"

namespace cellpath::core {

absl::StatusOr<Toolpath> ParseGcode(std::string_view text, const std::string& source,
                                    const ToolpathReadOptions& options) {
  return gcode::RunProgram(absl::string_view(text.data(), text.size()), source, options);
}

absl::StatusOr<Toolpath> ReadGcode(const std::string& path, const ToolpathReadOptions& options) {
  return ReadToolpath(path, ToolpathFormat::kGcode, options);
}

}  // namespace cellpath::core
