#include "client/report.h"

#include <google/protobuf/util/json_util.h>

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

std::string PlanReportJson(const PlanResult& result) {
  const v1::PlanHeader& header = result.header;
  std::string json = "{\n";
  json += "  \"cell_id\": " + Quote(header.cell_id()) + ",\n";
  json += "  \"toolpath\": " + Quote(header.toolpath_name()) + ",\n";
  json += "  \"verdict\": " + std::string(PlanPassed(result) ? "\"pass\"" : "\"fail\"") + ",\n";
  json += "  \"header\": " + Indent(MessageJson(header), 2) + ",\n";
  json += "  \"summary\": " + Indent(SummaryJson(result.summary), 2) + ",\n";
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
