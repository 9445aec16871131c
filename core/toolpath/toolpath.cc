#include "core/toolpath/toolpath.h"

namespace cellpath::core {

const char* StopKindName(StopKind kind) {
  switch (kind) {
    case StopKind::kNone:
      return "none";
    case StopKind::kExactStop:
      return "exact_stop";
    case StopKind::kDwell:
      return "dwell";
    case StopKind::kProgramStop:
      return "program_stop";
    case StopKind::kToolChange:
      return "tool_change";
  }
  return "none";
}

}  // namespace cellpath::core
