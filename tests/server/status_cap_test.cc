// ToGrpcStatus caps a message at kMaxStatusMessageChars and says how much it cut.

#include <string>

#include <gtest/gtest.h>

#include "absl/status/status.h"
#include "server/status.h"

namespace cellpath::server {
namespace {

TEST(StatusCapTest, ALongMessageIsCutSayingHowManyBytesWereCut) {
  const std::string message(5000, 'x');
  const grpc::Status status = ToGrpcStatus(absl::InvalidArgumentError(message));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const std::string& text = status.error_message();
  EXPECT_LE(text.size(), kMaxStatusMessageChars);
  const size_t kept = text.find("...");
  ASSERT_NE(kept, std::string::npos) << text;
  EXPECT_EQ(text.substr(kept), "... (" + std::to_string(5000 - kept) + " more bytes)") << text;
  // A short one is left alone.
  EXPECT_EQ(ToGrpcStatus(absl::InvalidArgumentError("short")).error_message(), "short");
}

}  // namespace
}  // namespace cellpath::server
