#pragma once
// Bearer-token authentication of cellpath.v1 calls (cellpathd --token-file). Every
// cellpath.v1 handler calls Authorize first; grpc.health.v1 (probes) and server reflection
// (when enabled) are not cellpath.v1 and ask for nothing beyond the channel.
//
// A client sends `authorization: Bearer <token>` metadata. The tokens are compared in
// constant time: how long a check takes depends on the length of what the client sent,
// never on the tokens or on where a guess goes wrong. No message repeats a token.

#include <string>
#include <string_view>
#include <vector>

#include <grpcpp/server_context.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace cellpath::server {

/// Shortest and longest token a token file may hold [characters].
inline constexpr std::size_t kMinTokenChars = 16;
inline constexpr std::size_t kMaxTokenChars = 4096;

/// The tokens a server accepts; without any, every call is accepted (no --token-file).
class Authenticator {
 public:
  /// Accepts every call.
  Authenticator() = default;

  /// The tokens of a token file: one per line (a file with one line is a single token);
  /// blank lines and lines starting with '#' are skipped, spaces around a token ignored. A
  /// token is kMinTokenChars to kMaxTokenChars printable ASCII characters without spaces
  /// (`openssl rand -hex 32` makes one). @returns NotFoundError when the file cannot be read,
  /// InvalidArgumentError naming the file and line (never the token) for a bad token or a
  /// file without one.
  static absl::StatusOr<Authenticator> FromTokenFile(const std::string& path);

  /// The same rules for tokens given directly (`source` names them in messages).
  static absl::StatusOr<Authenticator> FromTokens(const std::vector<std::string>& tokens,
                                                  const std::string& source = "tokens");

  /// True when calls need a token.
  bool required() const { return !tokens_.empty(); }
  /// How many tokens are accepted.
  std::size_t token_count() const { return tokens_.size(); }

  /// True when `presented` is one of the tokens. Every token is compared, each in time
  /// that depends on presented.size() only.
  bool Accepts(std::string_view presented) const;

 private:
  std::vector<std::string> tokens_;
};

/// OK when the call may proceed: no token is required, or its `authorization` metadata is
/// `Bearer <token>` with a token `authenticator` accepts. @returns UnauthenticatedError
/// otherwise, saying what is missing or wrong without repeating what was sent.
absl::Status Authorize(const grpc::ServerContextBase& context, const Authenticator& authenticator);

}  // namespace cellpath::server
