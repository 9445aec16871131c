#include "client/report.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cstdio>

namespace cellpath::client {

std::string MessageJson(const google::protobuf::Message& message, bool indent) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = indent;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string json;
  if (!google::protobuf::util::MessageToJsonString(message, &json, options).ok()) return "null";
  while (!json.empty() && json.back() == '\n') json.pop_back();
  return json;
}

namespace {

// Indents every line but the first by `spaces`.
std::string Indent(const std::string& text, int spaces) {
  std::string out;
  const std::string pad(static_cast<size_t>(spaces), ' ');
  for (char c : text) {
    out += c;
    if (c == '\n') out += pad;
  }
  return out;
}

// MessageJson of the summary, its corners printed one by one into the list protobuf leaves
// empty: the same text, without converting a dense program's 100,000 corners as one message
// (which takes about ten times the report's size in memory).
std::string SummaryJson(const v1::PlanSummary& summary) {
  const auto& corners = summary.trajectory().corners();
  if (corners.empty()) return MessageJson(summary);
  v1::PlanSummary without = summary;
  without.mutable_trajectory()->clear_corners();
  std::string json = MessageJson(without);
  const std::string empty = "\"corners\": []";
  const size_t at = json.find(empty);
  if (at == std::string::npos) return MessageJson(summary);
  std::string list = "\"corners\": [";
  for (int i = 0; i < corners.size(); ++i) {
    list += (i == 0 ? "\n   " : ",\n   ") + Indent(MessageJson(corners.Get(i)), 3);
  }
  list += "\n  ]";
  return json.replace(at, empty.size(), list);
}

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      static const char kHex[] = "0123456789abcdef";
      out += "\\u00";
      out += kHex[(c >> 4) & 0xf];
      out += kHex[c & 0xf];
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

std::string MovesText(int waypoints, int planned_moves, int dropped) {
  // The program's moves as its author counts them (every pose after the first), and the
  // planned ones beside them where the plan has fewer: the server's log says the same.
  const int moves = std::max(0, waypoints - 1);
  std::string text = std::to_string(waypoints) + " waypoints, " + std::to_string(moves) + " moves";
  if (planned_moves == moves) return text;
  text += " (" + std::to_string(planned_moves) + " planned: ";
  if (dropped < 0) return text + "repeated poses dropped, dense stretches joined into chords)";
  const int joined = moves - planned_moves - dropped;
  std::string why;
  if (dropped > 0) {
    why = std::to_string(dropped) + " repeated pose" + (dropped == 1 ? "" : "s") + " dropped";
  }
  if (joined > 0) {
    why += (why.empty() ? "" : ", ") + std::to_string(joined) + " waypoint" +
           (joined == 1 ? "" : "s") + " joined into " + (joined == 1 ? "a chord" : "chords");
  }
  return text + why + ")";
}

bool PlanPassed(const PlanResult& result) {
  const v1::PlanSummary& summary = result.summary;
  if (!summary.pass() || summary.trajectory().unreachable_sample_count() != 0) return false;
  for (const v1::CornerSummary& c : summary.trajectory().corners()) {
    if (!c.within_tolerance()) return false;
  }
  for (const v1::PlanNote& note : summary.notes()) {
    if (note.kind() == v1::PLAN_NOTE_KIND_UNREACHABLE ||
        note.kind() == v1::PLAN_NOTE_KIND_TOLERANCE_NOT_MET) {
      return false;
    }
  }
  return true;
}

std::string IncompleteSentence(const StreamEnd& end) {
  std::string reason;
  if (end.stopped_by == "deadline") {
    reason = "the deadline";
  } else if (end.stopped_by == "interrupt") {
    reason = "an interrupt (SIGINT)";
  } else if (end.stopped_by == "cancelled") {
    reason = "the server's cancellation";
  } else if (end.stopped_by == "connection_lost") {
    reason = "the lost connection";
  } else {
    reason = "an error";
  }
  char when[64] = "";
  if (end.last_t_s >= 0) std::snprintf(when, sizeof when, ", the last at t_s %.6f", end.last_t_s);
  return std::to_string(end.samples) + " samples" + when + "; stopped by " + reason + " (" +
         end.status_code + ": " + end.status_message + ")";
}

std::string PlanReportJson(const PlanResult& result) {
  const v1::PlanHeader& header = result.header;
  const StreamEnd& end = result.end;
  std::string json = "{\n";
  json += "  \"cell_id\": " + Quote(header.cell_id()) + ",\n";
  json += "  \"toolpath\": " + Quote(header.toolpath_name()) + ",\n";
  const char* verdict = !end.complete        ? "\"incomplete\""
                        : PlanPassed(result) ? "\"pass\""
                                             : "\"fail\"";
  json += "  \"verdict\": " + std::string(verdict) + ",\n";
  json += "  \"complete\": " + std::string(end.complete ? "true" : "false") + ",\n";
  if (!end.complete) {
    json += "  \"stopped_by\": " + Quote(end.stopped_by) + ",\n";
    json += "  \"status_code\": " + Quote(end.status_code) + ",\n";
    json += "  \"status_message\": " + Quote(end.status_message) + ",\n";
    json += "  \"samples_received\": " + std::to_string(end.samples) + ",\n";
    char t[64];
    std::snprintf(t, sizeof t, "%.6f", end.last_t_s);
    json += "  \"last_sample_t_s\": " + std::string(end.last_t_s >= 0 ? t : "null") + ",\n";
  }
  json += "  \"header\": " + Indent(MessageJson(header), 2) + ",\n";
  if (result.has_summary) {
    json += "  \"summary\": " + Indent(SummaryJson(result.summary), 2) + ",\n";
  }
  json += "  \"events\": [";
  for (size_t i = 0; i < result.events.size(); ++i) {
    json += (i == 0 ? "\n    " : ",\n    ") + Indent(MessageJson(result.events[i]), 4);
  }
  json += result.events.empty() ? "]\n" : "\n  ]\n";
  json += "}\n";
  return json;
}

std::string ValidateReportJson(const v1::ValidateTrajectoryResponse& response) {
  std::string json = "{\n";
  json += "  \"cell_id\": " + Quote(response.cell_id()) + ",\n";
  json +=
      "  \"verdict\": " + std::string(response.summary().pass() ? "\"pass\"" : "\"fail\"") + ",\n";
  json += "  \"response\": " + Indent(MessageJson(response), 2) + "\n";
  json += "}\n";
  return json;
}

}  // namespace cellpath::client
