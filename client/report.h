#pragma once
// The machine-readable report of a plan (`--json`, and the records `cellpath regress`
// compares): protobuf JSON of the API messages, field names as in the .proto files.

#include <string>
#include <vector>

#include "cellpath/v1/trajectory_service.pb.h"

namespace cellpath::client {

/// How a plan stream ended. A stream that did not end with its summary and an OK status left
/// partial outputs, which say so (the CSV's footer, the JSON report's "complete").
struct StreamEnd {
  bool complete = false;  ///< the summary arrived and the call ended OK
  /// Why it stopped when not complete: "deadline" (--timeout or the server's time limit),
  /// "interrupt" (SIGINT), "cancelled" (by the server), "connection_lost" (UNAVAILABLE), or
  /// "error" (any other status: an error mid-stream, or a refusal).
  std::string stopped_by;
  std::string status_code;     ///< the gRPC status code's name, e.g. "DEADLINE_EXCEEDED"
  std::string status_message;  ///< the server's (or gRPC's) message
  long long samples = 0;       ///< samples received
  double last_t_s = -1;        ///< time of the last sample received [s]; -1 when none
};

/// What a plan stream delivered besides the samples. The corners the chunks brought are put
/// into summary.trajectory.corners, as a whole summary has them.
struct PlanResult {
  v1::PlanHeader header;
  std::vector<v1::Event> events;
  v1::PlanSummary summary;
  /// The commanded polyline (the chunks' waypoint positions, in order).
  std::vector<v1::Position> waypoint_positions;
  bool has_header = false, has_summary = false;
  StreamEnd end;
};

/// One sentence for a partial output: "475000 samples, the last at t_s 1900.004; stopped by
/// the deadline (DEADLINE_EXCEEDED: ...)". `end` is not complete.
std::string IncompleteSentence(const StreamEnd& end);

/// The verdict of a plan (`cellpath plan` exits 1 without it, `validate` too): the
/// summary's pass, every corner within its tolerance, no unreachable sample, and no planner
/// note of an unreachable pose or a corner over its tolerance (an unreachable stretch that
/// no sample hit, or a server that counted only the samples, still fails).
bool PlanPassed(const PlanResult& result);

/// "15156 waypoints, 15155 moves (15153 planned: 1 repeated pose dropped, 1 waypoint joined
/// into a chord)": the program's moves as its author counts them (waypoints − 1), and where
/// the plan has fewer, how many and why. `dropped` is the number of repeated poses dropped
/// (PlanHeader.repeated_pose_count); the rest were joined into chords of dense stretches.
/// −1 when not known: the reasons are named without counts. cellpathd's log line counts the
/// same way.
std::string MovesText(int waypoints, int planned_moves, int dropped = -1);

/// The JSON report: {"cell_id", "toolpath", "verdict": "pass"|"fail" (PlanPassed) or
/// "incomplete", "complete": true|false, and when not complete "stopped_by", "status_code",
/// "status_message", "samples_received", "last_sample_t_s" (StreamEnd); then "header",
/// "summary" (with the corners; absent when the stream stopped before it), "events" (those
/// received)}; two-space indented, one key per line.
std::string PlanReportJson(const PlanResult& result);

/// The JSON report of a ValidateTrajectory answer: {"cell_id", "verdict", "response"}.
std::string ValidateReportJson(const v1::ValidateTrajectoryResponse& response);

/// Protobuf JSON of one message (proto field names, unset scalars printed as their zero).
std::string MessageJson(const google::protobuf::Message& message, bool indent = true);

}  // namespace cellpath::client
