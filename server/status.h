#pragma once
// The one mapping from core's absl::Status to the gRPC status a client sees (STYLE.md §7).

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <grpcpp/support/status.h>

#include "absl/status/status.h"

namespace cellpath::server {

/// Longest status message sent to a client [characters] (TF Serving caps at 1024).
inline constexpr std::size_t kMaxStatusMessageChars = 1024;

/// The gRPC status of a core status: the same code (abseil keeps its codes identical to
/// google.rpc.Code) and message, its server paths scrubbed (ScrubPaths, with the roots of
/// every live MessageRoot), capped at kMaxStatusMessageChars (cut at a character boundary,
/// ending in "... (N more bytes)").
grpc::Status ToGrpcStatus(const absl::Status& status);

/// What a client may see of `message`: every absolute path in it rewritten. A path under
/// one of `roots` (cells roots, absolute) becomes relative to it
/// (`/srv/cells/paper/robot/kr6.urdf:12: ...` → `paper/robot/kr6.urdf:12: ...`), a root
/// itself `<cells root>`, and any other absolute path its file name after
/// kOutsideRootLabel (`<outside the cells root>/link1.stl`). A path starts with '/' at the
/// start of the message, after a space, a quote, `(`, `[`, `<`, `=` or `,`, or after
/// `file://`; it ends at a space, a quote, `)`, `]`, `>`, `,`, `;` or `:`. Units (mm/s) and
/// URIs (package://name/...) are left as they are.
std::string ScrubPaths(std::string_view message, const std::vector<std::string>& roots);

/// The label that stands for the folders of a path outside every cells root.
inline constexpr char kOutsideRootLabel[] = "<outside the cells root>";

/// Registers a cells root for ToGrpcStatus's scrub while the object lives (CellpathServer
/// holds one for its root; several servers in one process each register theirs).
class MessageRoot {
 public:
  explicit MessageRoot(std::string root);
  ~MessageRoot();
  MessageRoot(const MessageRoot&) = delete;
  MessageRoot& operator=(const MessageRoot&) = delete;

 private:
  std::string root_;
};

/// Runs a handler body with the last-resort catch of STYLE.md §7: an exception that escapes
/// it is logged to stderr and becomes INTERNAL (never UNKNOWN, never a crash).
grpc::Status GuardHandler(const char* method, const std::function<grpc::Status()>& body);
/// GuardHandler for a call's work, which returns an absl::Status (INTERNAL on an exception).
absl::Status GuardWork(const char* method, const std::function<absl::Status()>& body);

}  // namespace cellpath::server
