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
  /// The program's moves as its author counts them (input poses − 1), and those planned
  /// (repeated poses dropped); the line prints the planned count only where it differs.
  void set_moves(std::int64_t moves) { moves_ = moves; }
  void set_planned_moves(std::int64_t planned) { planned_moves_ = planned; }
  /// Repeated poses dropped (PlanOutline::repeated_poses); the rest of the difference was joined
  /// into chords. −1: not known.
  void set_dropped_poses(std::int64_t dropped) { dropped_poses_ = dropped; }
  void set_samples(std::int64_t samples) { samples_ = samples; }

  /// Writes the line (`cellpathd: PlanToolpath cell=paper moves=7 samples=494 ms=41.2
  /// status=OK`; `moves=15155 (15153 planned: 1 repeated pose dropped, 1 waypoint joined into a
  /// chord)` where they differ, as the CLI says it)
  /// and returns `status`.
  grpc::Status Finish(const grpc::Status& status) const;

 private:
  const char* method_;
  std::chrono::steady_clock::time_point start_;
  std::string cell_;
  std::int64_t moves_ = -1, planned_moves_ = -1, dropped_poses_ = -1, samples_ = -1;
};

}  // namespace cellpath::server
