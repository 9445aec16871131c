#include "core/toolpath/apt_cl_records.h"

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/toolpath/apt_cl.h"
#include "core/toolpath/toolpath_reader_internal.h"

namespace cellpath::core::internal {
namespace {

// First line of the listing header NX's Information window writes before the CLSF.
constexpr absl::string_view kNxHeaderStart = "INFORMATION LISTING CREATED BY";

// A line of '=', '-', '*' or '_' only (NX's listing frames its header with them).
bool IsSeparatorLine(absl::string_view line) {
  if (line.size() < 3) return false;
  for (char c : line) {
    if (c != '=' && c != '-' && c != '*' && c != '_') return false;
  }
  return true;
}

// A header line "Key : value" (Date, Current work part, Node name, ...): a key of letters,
// digits, blanks and '.', '_' before the first ':' and no '/' in it.
bool IsHeaderFieldLine(absl::string_view line) {
  const std::size_t colon = line.find(':');
  if (colon == absl::string_view::npos || colon == 0) return false;
  const absl::string_view key = Trim(line.substr(0, colon));
  if (key.empty()) return false;
  for (char c : key) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (!absl::ascii_isalnum(u) && c != ' ' && c != '\t' && c != '.' && c != '_') return false;
  }
  return absl::ascii_isalpha(static_cast<unsigned char>(key[0]));
}

}  // namespace

bool IsNxListingNote(absl::string_view text) {
  constexpr absl::string_view kPrefix = "Tool Path Listing has ";
  constexpr absl::string_view kSuffix = " lines.";
  if (!absl::StartsWith(text, kPrefix) || !absl::EndsWith(text, kSuffix)) return false;
  const absl::string_view count =
      text.substr(kPrefix.size(), text.size() - kPrefix.size() - kSuffix.size());
  if (count.empty()) return false;
  for (char c : count) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

absl::Status SplitAptRecords(absl::string_view text, const std::string& source,
                             InterruptPoller* poller, std::vector<AptRecord>* records,
                             AptListingHeader* listing_header) {
  int line_number = 0;
  LineSplitter lines(text);
  absl::string_view line;
  AptRecord pending;
  bool continued = false;
  // NX's listing header: only before the first record (apt_cl.h).
  enum class Header { kMaybe, kIn, kDone } header = Header::kMaybe;
  std::vector<AptRecord> frame_lines;  // separator lines that may open the header
  int header_first = 0, header_last = 0;
  std::string header_creator;
  while (lines.Next(&line)) {
    line_number = lines.line_number();
    if (absl::Status s = poller->Poll(kReading); !s.ok()) return s;
    if (absl::Status s = CheckLine(source, line_number, line, kMaxAptClLines, kMaxAptClLineBytes);
        !s.ok()) {
      return s;
    }
    if (header != Header::kDone && !continued) {
      const absl::string_view trimmed = Trim(line);
      if (trimmed.empty()) continue;
      if (header == Header::kMaybe && IsSeparatorLine(trimmed)) {
        frame_lines.push_back(AptRecord{line_number, std::string(trimmed)});
        continue;
      }
      if (header == Header::kMaybe && absl::StartsWithIgnoreCase(trimmed, kNxHeaderStart)) {
        header = Header::kIn;
        header_first = frame_lines.empty() ? line_number : frame_lines.front().line;
        header_last = line_number;
        frame_lines.clear();
        const std::size_t colon = trimmed.find(':');
        if (colon != absl::string_view::npos) {
          header_creator = std::string(Trim(trimmed.substr(colon + 1)));
        }
        continue;
      }
      if (header == Header::kIn && (IsSeparatorLine(trimmed) || IsHeaderFieldLine(trimmed))) {
        header_last = line_number;
        continue;
      }
      if (header == Header::kIn) {
        *listing_header = AptListingHeader{header_first, header_last, header_creator};
      }
      header = Header::kDone;
      // Separator lines not followed by the header are records (and refused as such).
      for (AptRecord& frame : frame_lines) records->push_back(std::move(frame));
      frame_lines.clear();
    }
    if (const std::size_t comment = line.find("$$"); comment != absl::string_view::npos) {
      line = line.substr(0, comment);
    }
    line = Trim(line);
    if (line.empty()) continue;
    const bool continues = line.back() == '$';
    if (continues) line = Trim(line.substr(0, line.size() - 1));
    if (!continued) {
      pending.line = line_number;
      pending.text.clear();
    }
    if (pending.text.size() + line.size() > kMaxAptClRecordBytes) {
      return absl::InvalidArgumentError(absl::StrCat(source, ":", pending.line,
                                                     ": record is longer than the limit of ",
                                                     kMaxAptClRecordBytes, " bytes"));
    }
    pending.text.append(line.data(), line.size());
    continued = continues;
    if (!continued) records->push_back(std::move(pending));
  }
  if (continued) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ":", pending.line,
                     ": record continues ('$' at the end of a line) but the file ends"));
  }
  if (header == Header::kIn) {
    *listing_header = AptListingHeader{header_first, header_last, header_creator};
  }
  for (AptRecord& frame : frame_lines) records->push_back(std::move(frame));
  return absl::OkStatus();
}

}  // namespace cellpath::core::internal
