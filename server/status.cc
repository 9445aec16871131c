#include "server/status.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <mutex>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"

namespace cellpath::server {
namespace {

// Cuts `text` to at most `limit` bytes without splitting a UTF-8 sequence, ending in
// "... (N more bytes)" so that the client knows how much was cut.
std::string Cap(std::string text, std::size_t limit) {
  if (text.size() <= limit) return text;
  constexpr std::size_t kSuffix = 32;  // "... (" + up to 20 digits + " more bytes)"
  std::size_t end = limit > kSuffix ? limit - kSuffix : 0;
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  const std::size_t cut = text.size() - end;
  text.resize(end);
  return absl::StrCat(text, "... (", cut, " more bytes)");
}

// The cells roots of the live MessageRoot objects (one entry per object).
std::mutex& RootsMutex() {
  static std::mutex mutex;
  return mutex;
}
std::vector<std::string>& Roots() {
  static std::vector<std::string> roots;
  return roots;
}

bool StartsPathAfter(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\'' || c == '"' || c == '`' || c == '(' ||
         c == '[' || c == '<' || c == '=' || c == ',';
}

bool EndsPath(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\'' || c == '"' || c == '`' || c == ')' ||
         c == ']' || c == '>' || c == ',' || c == ';' || c == ':';
}

// Whether an absolute path starts at message[i] (a '/').
bool PathStartsAt(std::string_view message, std::size_t i) {
  if (message[i] != '/' || i + 1 >= message.size() || EndsPath(message[i + 1])) return false;
  if (i == 0 || StartsPathAfter(message[i - 1])) return true;
  constexpr std::string_view kFile = "file://";
  return i >= kFile.size() && message.substr(i - kFile.size(), kFile.size()) == kFile;
}

// What a client sees of the absolute path `path`.
std::string ScrubPath(std::string_view path, const std::vector<std::string>& roots) {
  std::string_view best;
  for (const std::string& root : roots) {
    std::string_view r(root);
    while (r.size() > 1 && r.back() == '/') r.remove_suffix(1);
    if (r.size() <= best.size() || path.substr(0, r.size()) != r) continue;
    if (path.size() == r.size() || path[r.size()] == '/' || r == "/") best = r;
  }
  if (!best.empty()) {
    std::string_view rest = path.substr(best.size());
    while (!rest.empty() && rest.front() == '/') rest.remove_prefix(1);
    return rest.empty() ? std::string("<cells root>") : std::string(rest);
  }
  std::string_view name = path;
  while (name.size() > 1 && name.back() == '/') name.remove_suffix(1);
  name = name.substr(name.rfind('/') + 1);
  return std::string(kOutsideRootLabel) + "/" + std::string(name);
}

}  // namespace

std::string ScrubPaths(std::string_view message, const std::vector<std::string>& roots) {
  std::string out;
  out.reserve(message.size());
  std::size_t i = 0;
  while (i < message.size()) {
    if (!PathStartsAt(message, i)) {
      out.push_back(message[i++]);
      continue;
    }
    std::size_t end = i;
    while (end < message.size() && !EndsPath(message[end])) ++end;
    out += ScrubPath(message.substr(i, end - i), roots);
    i = end;
  }
  return out;
}

MessageRoot::MessageRoot(std::string root) : root_(std::move(root)) {
  std::lock_guard<std::mutex> lock(RootsMutex());
  Roots().push_back(root_);
}

MessageRoot::~MessageRoot() {
  std::lock_guard<std::mutex> lock(RootsMutex());
  std::vector<std::string>& roots = Roots();
  const auto it = std::find(roots.begin(), roots.end(), root_);
  if (it != roots.end()) roots.erase(it);
}

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  const int code = static_cast<int>(status.code());
  // Codes 1..16 are the same in absl, google.rpc and gRPC; anything else is a bug.
  const grpc::StatusCode grpc_code =
      code >= 1 && code <= 16 ? static_cast<grpc::StatusCode>(code) : grpc::StatusCode::UNKNOWN;
  std::vector<std::string> roots;
  {
    std::lock_guard<std::mutex> lock(RootsMutex());
    roots = Roots();
  }
  return grpc::Status(
      grpc_code,
      Cap(ScrubPaths(std::string_view(status.message().data(), status.message().size()), roots),
          kMaxStatusMessageChars));
}

absl::Status GuardWork(const char* method, const std::function<absl::Status()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cellpathd: %s: internal error: %s\n", method, e.what());
  } catch (...) {
    std::fprintf(stderr, "cellpathd: %s: internal error: unknown exception\n", method);
  }
  return absl::InternalError(
      absl::StrCat("internal error in ", method, "; the server keeps serving"));
}

grpc::Status GuardHandler(const char* method, const std::function<grpc::Status()>& body) {
  grpc::Status result;
  const absl::Status guarded = GuardWork(method, [&] {
    result = body();
    return absl::OkStatus();
  });
  return guarded.ok() ? result
                      : grpc::Status(grpc::StatusCode::INTERNAL, std::string(guarded.message()));
}

}  // namespace cellpath::server
