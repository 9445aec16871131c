#pragma once
// One log line per request on stderr: method, cell, moves, samples, duration and status code.

#include <chrono>
#include <cstdint>
#include <string>

#include <grpcpp/support/status.h>

namespace cellpath::server {

class RequestLog {
 public:
  explicit RequestLog(const char* method)
      : method_(method), start_(std::chrono::steady_clock::now()) {}

  const char* method() const { return method_; }
  void set_cell(const std::string& cell) { cell_ = cell; }
  void set_moves(std::int64_t moves) { moves_ = moves; }
  void set_samples(std::int64_t samples) { samples_ = samples; }

  /// Writes the line (`cellpathd: PlanToolpath cell=paper moves=7 samples=494 ms=41.2
  /// status=OK`) and returns `status`.
  grpc::Status Finish(const grpc::Status& status) const;

 private:
  const char* method_;
  std::chrono::steady_clock::time_point start_;
  std::string cell_;
  std::int64_t moves_ = -1, samples_ = -1;
};

}  // namespace cellpath::server
