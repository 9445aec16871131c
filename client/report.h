#pragma once
// The machine-readable report of a plan (`--json`, and the records `cellpath regress`
// compares): protobuf JSON of the API messages, field names as in the .proto files.

#include <string>
#include <vector>

#include "cellpath/v1/trajectory_service.pb.h"

namespace cellpath::client {

/// What a plan stream delivered besides the samples. The corners the chunks brought are put
/// into summary.trajectory.corners, as a whole summary has them.
struct PlanResult {
  v1::PlanHeader header;
  std::vector<v1::Event> events;
  v1::PlanSummary summary;
  /// The commanded polyline (the chunks' waypoint positions, in order).
  std::vector<v1::Position> waypoint_positions;
  bool has_header = false, has_summary = false;
};

/// The verdict of a plan (`cellpath plan` exits 1 without it, `validate` too): the
/// summary's pass, every corner within its tolerance, no unreachable sample, and no planner
/// note of an unreachable pose or a corner over its tolerance (an unreachable stretch that
/// no sample hit, or a server that counted only the samples, still fails).
bool PlanPassed(const PlanResult& result);

/// The JSON report: {"cell_id", "toolpath", "verdict": "pass"|"fail" (PlanPassed), "header",
/// "summary" (with the corners), "events"}; two-space indented, one key per line.
std::string PlanReportJson(const PlanResult& result);

/// The JSON report of a ValidateTrajectory answer: {"cell_id", "verdict", "response"}.
std::string ValidateReportJson(const v1::ValidateTrajectoryResponse& response);

/// Protobuf JSON of one message (proto field names, unset scalars printed as their zero).
std::string MessageJson(const google::protobuf::Message& message, bool indent = true);

}  // namespace cellpath::client
