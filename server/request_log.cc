#include "server/request_log.h"

#include <cstdio>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace cellpath::server {
namespace {

const char* CodeName(grpc::StatusCode code) {
  static const char* const kNames[] = {"OK",
                                       "CANCELLED",
                                       "UNKNOWN",
                                       "INVALID_ARGUMENT",
                                       "DEADLINE_EXCEEDED",
                                       "NOT_FOUND",
                                       "ALREADY_EXISTS",
                                       "PERMISSION_DENIED",
                                       "RESOURCE_EXHAUSTED",
                                       "FAILED_PRECONDITION",
                                       "ABORTED",
                                       "OUT_OF_RANGE",
                                       "UNIMPLEMENTED",
                                       "INTERNAL",
                                       "UNAVAILABLE",
                                       "DATA_LOSS",
                                       "UNAUTHENTICATED"};
  const int i = static_cast<int>(code);
  return i >= 0 && i <= 16 ? kNames[i] : "UNKNOWN";
}

}  // namespace

grpc::Status RequestLog::Finish(const grpc::Status& status) const {
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  std::string line = absl::StrCat("cellpathd: ", method_);
  // Cell ids come from clients: print them tamely.
  std::string cell = cell_.substr(0, 64);
  for (char& c : cell) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  }
  if (cell_.size() > 64) absl::StrAppend(&cell, "...+", cell_.size() - 64, "B");
  if (!cell.empty()) absl::StrAppend(&line, " cell=", cell);
  if (moves_ >= 0) absl::StrAppend(&line, " moves=", moves_);
  if (moves_ >= 0 && planned_moves_ >= 0 && planned_moves_ != moves_) {
    absl::StrAppend(&line, " (", planned_moves_, " planned: ");
    if (dropped_poses_ < 0) {
      absl::StrAppend(&line, "repeated poses dropped, dense stretches joined into chords)");
    } else {
      const std::int64_t joined = moves_ - planned_moves_ - dropped_poses_;
      std::string why;
      if (dropped_poses_ > 0) {
        absl::StrAppend(&why, dropped_poses_, " repeated pose", dropped_poses_ == 1 ? "" : "s",
                        " dropped");
      }
      if (joined > 0) {
        absl::StrAppend(&why, why.empty() ? "" : ", ", joined, " waypoint", joined == 1 ? "" : "s",
                        " joined into ", joined == 1 ? "a chord" : "chords");
      }
      absl::StrAppend(&line, why, ")");
    }
  }
  if (samples_ >= 0) absl::StrAppend(&line, " samples=", samples_);
  absl::StrAppend(&line, absl::StrFormat(" ms=%.1f status=%s", ms, CodeName(status.error_code())));
  line += '\n';
  std::fputs(line.c_str(), stderr);  // one call: lines of concurrent requests do not mix
  return status;
}

}  // namespace cellpath::server
