// cellpath regress DIR: replays every toolpath of every cell under DIR through cellpathd and
// compares the report with DIR/<cell>/regress/<toolpath>.json; --bless writes those files.

#include "client/regress.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "cellpath/v1/cell_service.grpc.pb.h"
#include "client/commands.h"
#include "client/flags.h"
#include "client/plan_stream.h"
#include "client/report.h"
#include "client/rpc.h"

namespace cellpath::client {

double ToleranceFor(const std::string& key) {
  const auto ends_with = [&](const char* suffix) {
    const std::string s(suffix);
    return key.size() >= s.size() && key.compare(key.size() - s.size(), s.size(), s) == 0;
  };
  if (ends_with("_deg_per_s3")) return 1.0;
  if (ends_with("_deg_per_s2")) return 1e-2;
  if (ends_with("_deg_per_s")) return 1e-3;
  if (ends_with("_mm_per_s")) return 1e-4;
  if (ends_with("_mm") || ends_with("_deg")) return 1e-4;
  if (ends_with("_s")) return 1e-6;
  return 1e-6;
}

namespace {

using google::protobuf::Value;

std::string Show(const Value& v) {
  switch (v.kind_case()) {
    case Value::kNullValue:
      return "null";
    case Value::kNumberValue: {
      char buffer[64];
      std::snprintf(buffer, sizeof buffer, "%.10g", v.number_value());
      return buffer;
    }
    case Value::kStringValue:
      return "\"" + v.string_value() + "\"";
    case Value::kBoolValue:
      return v.bool_value() ? "true" : "false";
    case Value::kStructValue:
      return "{...}";
    case Value::kListValue:
      return absl::StrCat("[", v.list_value().values_size(), " items]");
    default:
      return "?";
  }
}

// A short label of an array element for messages: its kind and move when it has them.
std::string Label(const Value& v) {
  if (v.kind_case() != Value::kStructValue) return Show(v);
  const auto& fields = v.struct_value().fields();
  std::string label;
  for (const char* key : {"kind", "move", "source_line", "t_start_s", "waypoint"}) {
    const auto it = fields.find(key);
    if (it == fields.end()) continue;
    absl::StrAppend(&label, label.empty() ? "" : " ", key, "=", Show(it->second));
  }
  return label.empty() ? std::string("{...}") : absl::StrCat("{", label, "}");
}

void Compare(const Value& e, const Value& a, const std::string& path, const std::string& key,
             std::vector<std::string>* out) {
  if (out->size() >= 50) return;
  if (e.kind_case() != a.kind_case()) {
    out->push_back(path + ": expected " + Show(e) + ", got " + Show(a));
    return;
  }
  switch (e.kind_case()) {
    case Value::kNumberValue: {
      const double x = e.number_value(), y = a.number_value();
      const double tolerance = ToleranceFor(key) + 1e-9 * std::max(std::abs(x), std::abs(y));
      if (!(std::abs(x - y) <= tolerance)) {
        char buffer[64];
        std::snprintf(buffer, sizeof buffer, " (difference %.3g, tolerance %.3g)", y - x,
                      tolerance);
        out->push_back(path + ": expected " + Show(e) + ", got " + Show(a) + buffer);
      }
      return;
    }
    case Value::kStringValue:
    case Value::kBoolValue:
    case Value::kNullValue:
      if (Show(e) != Show(a)) out->push_back(path + ": expected " + Show(e) + ", got " + Show(a));
      return;
    case Value::kListValue: {
      const auto& ev = e.list_value().values();
      const auto& av = a.list_value().values();
      const int n = std::min(ev.size(), av.size());
      for (int i = 0; i < n; ++i) {
        Compare(ev[i], av[i], path + "[" + std::to_string(i) + "]", key, out);
      }
      for (int i = n; i < ev.size() && out->size() < 50; ++i) {
        out->push_back(path + "[" + std::to_string(i) + "]: missing " + Label(ev[i]));
      }
      for (int i = n; i < av.size() && out->size() < 50; ++i) {
        out->push_back(path + "[" + std::to_string(i) + "]: unexpected " + Label(av[i]));
      }
      return;
    }
    case Value::kStructValue: {
      const auto& ef = e.struct_value().fields();
      const auto& af = a.struct_value().fields();
      std::vector<std::string> keys;
      for (const auto& [k, v] : ef) keys.push_back(k);
      for (const auto& [k, v] : af) {
        if (ef.find(k) == ef.end()) keys.push_back(k);
      }
      std::sort(keys.begin(), keys.end());
      for (const std::string& k : keys) {
        if (k == "message") continue;
        const std::string child = path.empty() ? k : path + "." + k;
        const auto ei = ef.find(k), ai = af.find(k);
        if (ai == af.end()) {
          out->push_back(child + ": missing (expected " + Show(ei->second) + ")");
        } else if (ei == ef.end()) {
          out->push_back(child + ": unexpected (got " + Show(ai->second) + ")");
        } else {
          Compare(ei->second, ai->second, child, k, out);
        }
      }
      return;
    }
    default:
      return;
  }
}

}  // namespace

std::vector<std::string> CompareJson(const std::string& expected, const std::string& actual) {
  Value e, a;
  if (!google::protobuf::util::JsonStringToMessage(expected, &e).ok()) {
    return {"the expected file is not JSON"};
  }
  if (!google::protobuf::util::JsonStringToMessage(actual, &a).ok()) {
    return {"the report is not JSON"};
  }
  std::vector<std::string> out;
  Compare(e, a, "", "", &out);
  return out;
}

std::string CellIdFromFlag(const std::string& value);  // plan_command.cc

int RunRegress(int argc, char** argv) {
  FlagSpec spec;
  spec.values = {"--server", "--cell"};
  spec.switches = {"--bless"};
  spec.max_positional = 1;
  Flags flags;
  constexpr char kUsage[] = "usage: cellpath regress DIR [--bless] [--cell ID] [--server ADDR]\n";
  if (std::string error = ParseFlags(argc, argv, 2, spec, &flags); !error.empty()) {
    std::cerr << kUsage;
    return Fail(error);
  }
  if (flags.positional.empty()) {
    std::cerr << kUsage;
    return Fail("regress needs the cells folder the server serves, e.g. cells/");
  }
  namespace fs = std::filesystem;
  const fs::path root = flags.positional[0];
  std::error_code code;
  if (!fs::is_directory(root, code)) return Fail(root.string() + ": is not a folder");
  std::vector<std::string> cells;
  for (const fs::directory_entry& entry : fs::directory_iterator(root, code)) {
    if (entry.is_directory() && fs::exists(entry.path() / "cell.yaml")) {
      cells.push_back(entry.path().filename().string());
    }
  }
  std::sort(cells.begin(), cells.end());
  if (flags.Has("--cell")) {
    const std::string only = CellIdFromFlag(flags.Get("--cell"));
    if (std::find(cells.begin(), cells.end(), only) == cells.end()) {
      return Fail("no cell '" + only + "' in " + root.string());
    }
    cells = {only};
  }
  if (cells.empty()) return Fail("no cell folders (with a cell.yaml) in " + root.string());

  std::string error;
  int connect_exit = kExitUnreachable;
  auto channel = Connect(flags, std::chrono::milliseconds(3000), &error, &connect_exit);
  if (!channel) return Fail(error, connect_exit);
  auto cell_stub = v1::CellService::NewStub(channel);
  const bool bless = flags.Has("--bless");
  int replayed = 0, differing = 0, written = 0;
  for (const std::string& cell_id : cells) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
    v1::GetCellRequest request;
    request.set_cell_id(cell_id);
    v1::GetCellResponse cell;
    const grpc::Status status = cell_stub->GetCell(&context, request, &cell);
    if (!status.ok()) {
      std::cerr << "cellpath: cell " << cell_id << ": ";
      return Fail(status);
    }
    for (const v1::CellToolpath& toolpath : cell.cell().toolpaths()) {
      const std::string name = cell_id + "/" + toolpath.name();
      ++replayed;
      PlanCall call;
      call.request.set_cell_id(cell_id);
      call.request.set_cell_toolpath_name(toolpath.name());
      call.request.mutable_options()->set_validate(true);
      call.timeout = std::chrono::minutes(10);
      PlanResult result;
      const grpc::Status planned = RunPlanCall(channel, call, &result);
      const fs::path expected_path = root / cell_id / "regress" / (toolpath.name() + ".json");
      if (!planned.ok()) {
        std::printf("FAIL  %s: %s (%s)\n", name.c_str(), planned.error_message().c_str(),
                    StatusCodeName(planned.error_code()));
        if (planned.error_code() == grpc::StatusCode::UNAVAILABLE) return kExitUnreachable;
        ++differing;
        continue;
      }
      const std::string report = PlanReportJson(result);
      if (bless) {
        fs::create_directories(expected_path.parent_path(), code);
        std::ofstream out(expected_path, std::ios::binary);
        out << report;
        out.close();
        if (!out) return Fail("cannot write " + expected_path.string());
        std::printf("wrote %s (%s, %zu events)\n", expected_path.string().c_str(),
                    result.summary.pass() ? "pass" : "fail", result.events.size());
        ++written;
        continue;
      }
      std::ifstream in(expected_path, std::ios::binary);
      if (!in) {
        std::printf("DIFF  %s: no expected file %s (write it with --bless)\n", name.c_str(),
                    expected_path.string().c_str());
        ++differing;
        continue;
      }
      std::stringstream expected;
      expected << in.rdbuf();
      const std::vector<std::string> differences = CompareJson(expected.str(), report);
      if (differences.empty()) {
        std::printf("ok    %s (%s, %zu events)\n", name.c_str(),
                    result.summary.pass() ? "pass" : "fail", result.events.size());
        continue;
      }
      ++differing;
      std::printf("DIFF  %s (%zu differences%s):\n", name.c_str(), differences.size(),
                  differences.size() >= 50 ? ", first 50" : "");
      for (const std::string& d : differences) std::printf("        %s\n", d.c_str());
    }
  }
  if (bless) {
    std::printf("%d expected files written\n", written);
    return kExitPass;
  }
  std::printf("%d toolpaths replayed, %d match, %d differ\n", replayed, replayed - differing,
              differing);
  return differing == 0 ? kExitPass : kExitViolation;
}

}  // namespace cellpath::client
