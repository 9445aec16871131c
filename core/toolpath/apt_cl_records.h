#pragma once
// The first step of the APT CL reader (apt_cl.h): the text split into records, NX's listing
// header found and skipped (not part of the public API).

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "core/common/interrupt.h"

namespace cellpath::core::internal {

/// A record: continuation lines joined, `$$` comments and continuation marks cut.
struct AptRecord {
  int line = 0;      ///< 1-based line of its first line
  std::string text;  ///< trimmed
};

/// NX's listing header, when the text starts with one (apt_cl.h).
struct AptListingHeader {
  int first_line = 0;  ///< 0: no header
  int last_line = 0;
  std::string creator;  ///< the value of "Information listing created by"
};

/// Splits `text` into records (apt_cl.h: comments, continuation, blank lines, the line
/// limits), skipping NX's listing header at its start and saying where it was.
/// @returns ResourceExhaustedError above kMaxAptClLines, InvalidArgumentError naming
///          `source` and the line for an overlong line or record or a record the file ends
///          inside, or the interrupt's status (polled through `poller`).
absl::Status SplitAptRecords(absl::string_view text, const std::string& source,
                             InterruptPoller* poller, std::vector<AptRecord>* records,
                             AptListingHeader* header);

/// NX's note after the last record, e.g. "Tool Path Listing has 388 lines.".
bool IsNxListingNote(absl::string_view text);

}  // namespace cellpath::core::internal
