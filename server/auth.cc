#include "server/auth.h"

#include <sys/stat.h>

#include <cstdint>
#include <fstream>
#include <iterator>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace cellpath::server {
namespace {

// Largest token file read [bytes]: room for hundreds of tokens.
constexpr std::uintmax_t kMaxTokenFileBytes = 1 << 20;

constexpr char kBearer[] = "bearer ";

// Why `token` cannot be a token, or empty. Never quotes the token.
std::string TokenProblem(std::string_view token) {
  if (token.size() < kMinTokenChars || token.size() > kMaxTokenChars) {
    return absl::StrCat("a token must have ", kMinTokenChars, " to ", kMaxTokenChars,
                        " characters, this one has ", token.size(),
                        " (make one with `openssl rand -hex 32`)");
  }
  for (const char c : token) {
    if (c < 0x21 || c > 0x7E) {
      return "a token must be printable ASCII without spaces (make one with `openssl rand -hex "
             "32`)";
    }
  }
  return "";
}

// `expected` == `presented`, in time that depends on presented.size() only: every byte of
// `presented` is visited and folded into `difference`, whatever the bytes are, and the
// lengths enter as one more difference. `expected` is never empty.
bool ConstantTimeEquals(std::string_view expected, std::string_view presented) {
  unsigned difference = expected.size() != presented.size() ? 1u : 0u;
  for (std::size_t i = 0; i < presented.size(); ++i) {
    difference |= static_cast<unsigned char>(presented[i]) ^
                  static_cast<unsigned char>(expected[i % expected.size()]);
  }
  return difference == 0;
}

}  // namespace

absl::StatusOr<Authenticator> Authenticator::FromTokens(const std::vector<std::string>& tokens,
                                                        const std::string& source) {
  Authenticator authenticator;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    if (const std::string problem = TokenProblem(tokens[i]); !problem.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(source, ": token ", i + 1, ": ", problem));
    }
    authenticator.tokens_.push_back(tokens[i]);
  }
  if (authenticator.tokens_.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": no token"));
  }
  return authenticator;
}

absl::StatusOr<Authenticator> Authenticator::FromTokenFile(const std::string& path) {
  struct stat info;
  if (::stat(path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
    return absl::NotFoundError(absl::StrCat("token file '", path, "' is not a readable file"));
  }
  if (static_cast<std::uintmax_t>(info.st_size) > kMaxTokenFileBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("token file '", path, "' is larger than ", kMaxTokenFileBytes, " bytes"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("token file '", path, "' cannot be read"));
  Authenticator authenticator;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const absl::string_view stripped = absl::StripAsciiWhitespace(line);
    const std::string_view token(stripped.data(), stripped.size());
    if (token.empty() || token.front() == '#') continue;
    if (const std::string problem = TokenProblem(token); !problem.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("token file '", path, "' line ", number, ": ", problem));
    }
    authenticator.tokens_.emplace_back(token);
  }
  if (in.bad()) return absl::DataLossError(absl::StrCat("token file '", path, "': read error"));
  if (authenticator.tokens_.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("token file '", path, "' holds no token (one per line; '#' comments)"));
  }
  return authenticator;
}

bool Authenticator::Accepts(std::string_view presented) const {
  bool accepted = false;
  for (const std::string& token : tokens_) {
    // Non-short-circuit: every token is compared, whichever matches.
    accepted = ConstantTimeEquals(token, presented) | accepted;
  }
  return accepted;
}

absl::Status Authorize(const grpc::ServerContextBase& context, const Authenticator& authenticator) {
  if (!authenticator.required()) return absl::OkStatus();
  const auto& metadata = context.client_metadata();
  const auto [first, last] = metadata.equal_range("authorization");
  if (first == last) {
    return absl::UnauthenticatedError(
        "this server requires a bearer token: send the metadata 'authorization: Bearer "
        "<token>' (cellpath: --token-file FILE or the CELLPATH_TOKEN environment variable)");
  }
  if (std::next(first) != last) {
    return absl::UnauthenticatedError("the call has more than one 'authorization' metadata entry");
  }
  const absl::string_view value(first->second.data(), first->second.size());
  const std::size_t scheme = sizeof(kBearer) - 1;
  if (value.size() <= scheme || !absl::EqualsIgnoreCase(value.substr(0, scheme), kBearer)) {
    return absl::UnauthenticatedError(
        "the 'authorization' metadata must be 'Bearer <token>' (the scheme is missing or "
        "not Bearer)");
  }
  const absl::string_view token = absl::StripLeadingAsciiWhitespace(value.substr(scheme));
  if (!authenticator.Accepts(std::string_view(token.data(), token.size()))) {
    return absl::UnauthenticatedError("the bearer token is not one this server accepts");
  }
  return absl::OkStatus();
}

}  // namespace cellpath::server
