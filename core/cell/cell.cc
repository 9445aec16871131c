#include "core/cell/cell.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <system_error>

#include <yaml-cpp/yaml.h>
#include "absl/status/status.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/cell/cell_internal.h"
#include "core/common/input_ranges.h"

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;

constexpr double kMmToM = 1e-3;
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr char kCellFile[] = "cell.yaml";

// A value as it may be quoted in a message: printable, short.
std::string Quote(const std::string& value) {
  constexpr std::size_t kMaxQuoted = 60;
  std::string quoted = absl::CHexEscape(value.substr(0, kMaxQuoted));
  if (value.size() > kMaxQuoted) quoted += "...";
  return absl::StrCat("'", quoted, "'");
}

bool IsFile(const fs::path& path) {
  std::error_code error;
  return fs::is_regular_file(path, error);
}

bool IsDirectory(const fs::path& path) {
  std::error_code error;
  return fs::is_directory(path, error);
}

// Reads cell.yaml and turns it into a Cell. Every message is "cell.yaml:<line>: <key> ...".
class CellLoader {
 public:
  // `files_read` (may be null) gets every file reference resolved, found or not.
  CellLoader(Cell* cell, std::vector<std::string>* files_read)
      : cell_(cell), files_read_(files_read) {}

  absl::Status Load(const YAML::Node& root) {
    if (!root.IsMap()) return Error(root, "", "the file must be a mapping of keys");
    if (absl::Status s = CheckKeys(
            root, "",
            {"name", "description", "robot", "tool", "workpiece", "fixtures", "environment",
             "allowed_collisions", "clearance_mm", "validation", "motion", "toolpaths"});
        !s.ok()) {
      return s;
    }
    if (absl::Status s = RequiredString(root, "name", "name", &cell_->name); !s.ok()) return s;
    if (cell_->name.empty()) return Error(root["name"], "name", "must not be empty");
    if (absl::Status s = OptionalString(root, "description", "description", &cell_->description);
        !s.ok()) {
      return s;
    }
    const YAML::Node robot = root["robot"];
    if (!robot) return Error(root, "", "missing required key 'robot'");
    if (absl::Status s = LoadRobot(robot); !s.ok()) return s;
    if (const YAML::Node tool = root["tool"]) {
      if (absl::Status s = LoadTool(tool); !s.ok()) return s;
    }
    if (const YAML::Node workpiece = root["workpiece"]) {
      if (absl::Status s = LoadWorkpiece(workpiece); !s.ok()) return s;
    }
    if (const YAML::Node fixtures = root["fixtures"]) {
      if (absl::Status s = LoadFixtures(fixtures); !s.ok()) return s;
    }
    if (const YAML::Node environment = root["environment"]) {
      if (absl::Status s = LoadEnvironment(environment); !s.ok()) return s;
    }
    if (const YAML::Node clearance = root["clearance_mm"]) {
      if (absl::Status s = InRange(clearance, "clearance_mm", kClearanceRange, kUnitMm,
                                   &cell_->validation.clearance);
          !s.ok()) {
        return s;
      }
      cell_->validation.clearance *= kMmToM;
    }
    if (const YAML::Node validation = root["validation"]) {
      if (absl::Status s = LoadValidation(validation); !s.ok()) return s;
    }
    for (int i = 0; i < kDof; ++i) {
      cell_->validation.joint_position_margins[i] =
          joint_position_margins_[i].value_or(cell_->validation.position_margin);
    }
    if (absl::Status s = CheckDynamicLimits(); !s.ok()) return s;
    if (const YAML::Node motion = root["motion"]) {
      if (absl::Status s = LoadMotion(motion); !s.ok()) return s;
    }
    if (const YAML::Node toolpaths = root["toolpaths"]) {
      if (absl::Status s = LoadToolpaths(toolpaths); !s.ok()) return s;
    }
    // Last: the pairs name bodies of everything above.
    if (const YAML::Node allowed = root["allowed_collisions"]) {
      if (absl::Status s = LoadAllowedCollisions(allowed); !s.ok()) return s;
    }
    return absl::OkStatus();
  }

 private:
  static int LineOf(const YAML::Node& node) {
    const YAML::Mark mark = node.Mark();
    return mark.is_null() ? 0 : mark.line + 1;
  }

  static std::string Prefix(const YAML::Node& node) {
    const int line = node ? LineOf(node) : 0;
    return line > 0 ? absl::StrCat(kCellFile, ":", line, ": ") : absl::StrCat(kCellFile, ": ");
  }

  static absl::Status Error(const YAML::Node& node, const std::string& key,
                            const std::string& message) {
    return absl::InvalidArgumentError(
        absl::StrCat(Prefix(node), key, key.empty() ? "" : " ", message));
  }

  static absl::Status NotFound(const YAML::Node& node, const std::string& key,
                               const std::string& message) {
    return absl::NotFoundError(absl::StrCat(Prefix(node), key, " ", message));
  }

  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : absl::StrCat(path, ".", key);
  }

  static std::string TypeName(const YAML::Node& node) {
    switch (node.Type()) {
      case YAML::NodeType::Map:
        return "a mapping";
      case YAML::NodeType::Sequence:
        return "a list";
      case YAML::NodeType::Null:
        return "empty";
      case YAML::NodeType::Scalar:
        return absl::StrCat("the value ", Quote(node.Scalar()));
      default:
        return "undefined";
    }
  }

  // Every key of `map` must be a known scalar key, each once.
  static absl::Status CheckKeys(const YAML::Node& map, const std::string& path,
                                std::initializer_list<const char*> known) {
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Node key = it->first;
      if (!key.IsScalar()) return Error(key, path, "has a key that is not a plain name");
      const std::string& name = key.Scalar();
      bool is_known = false;
      for (const char* k : known) is_known = is_known || name == k;
      if (!is_known) {
        return Error(key, path.empty() ? "" : path + ":",
                     absl::StrCat("unknown key ", Quote(name),
                                  " (known: ", absl::StrJoin(known, ", "), ")"));
      }
      if (!seen.insert(name).second) {
        return Error(key, Join(path, name), "is given twice");
      }
    }
    return absl::OkStatus();
  }

  static absl::Status ExpectMap(const YAML::Node& node, const std::string& path) {
    if (!node.IsMap())
      return Error(node, path, absl::StrCat("must be a mapping, got ", TypeName(node)));
    return absl::OkStatus();
  }

  static absl::Status String(const YAML::Node& node, const std::string& path, std::string* out) {
    if (!node.IsScalar()) {
      return Error(node, path, absl::StrCat("must be a string, got ", TypeName(node)));
    }
    *out = node.Scalar();
    return absl::OkStatus();
  }

  static absl::Status RequiredString(const YAML::Node& map, const char* key,
                                     const std::string& path, std::string* out) {
    const YAML::Node node = map[key];
    if (!node) return Error(map, "", absl::StrCat("missing required key '", path, "'"));
    return String(node, path, out);
  }

  static absl::Status OptionalString(const YAML::Node& map, const char* key,
                                     const std::string& path, std::string* out) {
    const YAML::Node node = map[key];
    if (!node) return absl::OkStatus();
    return String(node, path, out);
  }

  // true or false (as YAML 1.2 writes them).
  static absl::Status Bool(const YAML::Node& node, const std::string& path, bool* out) {
    if (node.IsScalar() && node.Tag() != "!") {
      const std::string& text = node.Scalar();
      if (text == "true" || text == "True" || text == "TRUE") {
        *out = true;
        return absl::OkStatus();
      }
      if (text == "false" || text == "False" || text == "FALSE") {
        *out = false;
        return absl::OkStatus();
      }
    }
    return Error(node, path, absl::StrCat("must be true or false, got ", TypeName(node)));
  }

  // A finite number written as a plain (unquoted) decimal or scientific scalar.
  static absl::Status Number(const YAML::Node& node, const std::string& path, double* out) {
    if (!node.IsScalar() || node.Tag() == "!") {
      return Error(node, path, absl::StrCat("must be a number, got ", TypeName(node)));
    }
    std::string_view text = node.Scalar();
    if (text.size() > 1 && text[0] == '+' && text[1] != '-' && text[1] != '+') {
      text.remove_prefix(1);
    }
    const char* last = text.data() + text.size();
    const auto [end, error] = std::from_chars(text.data(), last, *out);
    if (text.empty() || error != std::errc() || end != last || !std::isfinite(*out)) {
      return Error(node, path, absl::StrCat("must be a finite number, got ", Quote(node.Scalar())));
    }
    if (std::fpclassify(*out) == FP_SUBNORMAL) {
      return Error(node, path,
                   absl::StrCat("must not be a denormal number, got ", Quote(node.Scalar())));
    }
    return absl::OkStatus();
  }

  // A number within `range` (SI), written in `unit` (core/common/input_ranges.h); *out in
  // `unit`.
  static absl::Status InRange(const YAML::Node& node, const std::string& path,
                              const InputRange& range, const InputUnit& unit, double* out) {
    if (absl::Status s = Number(node, path, out); !s.ok()) return s;
    if (std::string v = RangeViolation(*out, range, unit); !v.empty()) return Error(node, path, v);
    return absl::OkStatus();
  }

  // length_unit: mm | m | in → metres per file unit.
  static absl::Status LengthUnit(const YAML::Node& node, const std::string& path, double* out) {
    std::string unit;
    if (absl::Status s = String(node, path, &unit); !s.ok()) return s;
    if (unit == "m") {
      *out = kMetre;
    } else if (unit == "mm") {
      *out = kMillimetre;
    } else if (unit == "in") {
      *out = kInch;
    } else {
      return Error(node, path, absl::StrCat("must be 'mm', 'm' or 'in', got ", Quote(unit)));
    }
    return absl::OkStatus();
  }

  // The optional length_unit and placement of a mesh-carrying entry.
  static absl::Status MeshUnitAndPlacement(const YAML::Node& entry, const std::string& path,
                                           double* unit, bool* unit_given, Isometry3* X) {
    if (const YAML::Node n = entry["length_unit"]) {
      if (absl::Status s = LengthUnit(n, Join(path, "length_unit"), unit); !s.ok()) return s;
      *unit_given = true;
    }
    if (const YAML::Node n = entry["placement"]) {
      if (absl::Status s = Placement(n, Join(path, "placement"), X); !s.ok()) return s;
    }
    return absl::OkStatus();
  }

  static absl::Status Vector(const YAML::Node& node, const std::string& path, Vector3* out,
                             const InputRange* range = nullptr, const InputUnit& unit = {}) {
    if (!node.IsSequence() || node.size() != 3) {
      return Error(node, path,
                   absl::StrCat("must be a list of 3 numbers, got ",
                                node.IsSequence() ? absl::StrCat("a list of ", node.size())
                                                  : TypeName(node)));
    }
    for (int i = 0; i < 3; ++i) {
      const std::string element = absl::StrCat(path, "[", i, "]");
      if (absl::Status s = range != nullptr ? InRange(node[i], element, *range, unit, &(*out)[i])
                                            : Number(node[i], element, &(*out)[i]);
          !s.ok()) {
        return s;
      }
    }
    return absl::OkStatus();
  }

  // {xyz_mm?, rpy_deg?} → an isometry in SI.
  static absl::Status Placement(const YAML::Node& node, const std::string& path, Isometry3* X) {
    if (absl::Status s = ExpectMap(node, path); !s.ok()) return s;
    if (absl::Status s = CheckKeys(node, path, {"xyz_mm", "rpy_deg"}); !s.ok()) return s;
    Vector3 xyz = Vector3::Zero(), rpy = Vector3::Zero();
    if (const YAML::Node n = node["xyz_mm"]) {
      if (absl::Status s = Vector(n, Join(path, "xyz_mm"), &xyz, &kCoordinateRange, kUnitMm);
          !s.ok()) {
        return s;
      }
    }
    if (const YAML::Node n = node["rpy_deg"]) {
      if (absl::Status s = Vector(n, Join(path, "rpy_deg"), &rpy, &kAngleRange, kUnitDeg);
          !s.ok()) {
        return s;
      }
    }
    *X = TransformFromXyzRpy(xyz * kMmToM, rpy * kDegToRad);
    return absl::OkStatus();
  }

  // Resolves a file reference and checks that the file exists.
  absl::Status ExistingFile(const YAML::Node& node, const std::string& path, std::string* out) {
    std::string uri;
    if (absl::Status s = String(node, path, &uri); !s.ok()) return s;
    absl::StatusOr<std::string> resolved = ResolveUri(*cell_, uri);
    if (!resolved.ok()) {
      return absl::Status(resolved.status().code(),
                          absl::StrCat(Prefix(node), path, ": ", resolved.status().message()));
    }
    if (files_read_ != nullptr) files_read_->push_back(*resolved);
    if (!IsFile(*resolved))
      return NotFound(node, path, absl::StrCat("file not found: ", Quote(uri)));
    *out = *resolved;
    return absl::OkStatus();
  }

  absl::Status LoadRobot(const YAML::Node& robot) {
    if (absl::Status s = ExpectMap(robot, "robot"); !s.ok()) return s;
    if (absl::Status s = CheckKeys(robot, "robot",
                                   {"urdf", "packages", "base_link", "flange_link", "placement",
                                    "joints", "estimated_limits"});
        !s.ok()) {
      return s;
    }
    if (const YAML::Node packages = robot["packages"]) {
      if (absl::Status s = LoadPackages(packages); !s.ok()) return s;
    }
    const YAML::Node urdf = robot["urdf"];
    if (!urdf) return Error(robot, "", "missing required key 'robot.urdf'");
    if (absl::Status s = ExistingFile(urdf, "robot.urdf", &cell_->urdf); !s.ok()) return s;

    RobotModelOptions options;
    if (absl::Status s = OptionalString(robot, "base_link", "robot.base_link", &options.base_link);
        !s.ok()) {
      return s;
    }
    if (absl::Status s =
            OptionalString(robot, "flange_link", "robot.flange_link", &options.flange_link);
        !s.ok()) {
      return s;
    }
    absl::StatusOr<RobotModel> model = RobotModel::FromUrdfFile(cell_->urdf, options);
    if (!model.ok()) {
      return absl::Status(model.status().code(),
                          absl::StrCat(Prefix(urdf), "robot.urdf: ", model.status().message()));
    }
    cell_->robot = *std::move(model);

    if (const YAML::Node placement = robot["placement"]) {
      if (absl::Status s = Placement(placement, "robot.placement", &cell_->X_WB); !s.ok()) {
        return s;
      }
    }
    if (const YAML::Node joints = robot["joints"]) {
      if (absl::Status s = LoadJoints(joints); !s.ok()) return s;
    }
    if (const YAML::Node estimated = robot["estimated_limits"]) {
      if (absl::Status s = String(estimated, "robot.estimated_limits", &estimated_limits_);
          !s.ok()) {
        return s;
      }
      if (estimated_limits_.empty()) {
        return Error(estimated, "robot.estimated_limits",
                     "must say how the limits were estimated, got an empty string");
      }
    }
    return absl::OkStatus();
  }

  // After robot.joints and validation: the joints without acceleration or jerk limits are a
  // warning naming them and the defaults used, or with validation.require_limits an error
  // naming them and the missing keys; robot.estimated_limits is a warning too.
  absl::Status CheckDynamicLimits() {
    std::vector<std::string> no_acceleration, no_jerk;
    for (int i = 0; i < kDof; ++i) {
      const std::string& name = cell_->robot.joints()[i].name;
      if (!acceleration_given_[i]) no_acceleration.push_back(name);
      if (!jerk_given_[i]) no_jerk.push_back(name);
    }
    if (!no_acceleration.empty() || !no_jerk.empty()) {
      std::vector<std::string> missing;
      if (!no_acceleration.empty()) {
        missing.push_back(
            absl::StrCat("no acceleration_deg_per_s2 for ", absl::StrJoin(no_acceleration, ", ")));
      }
      if (!no_jerk.empty()) {
        missing.push_back(absl::StrCat("no jerk_deg_per_s3 for ", absl::StrJoin(no_jerk, ", ")));
      }
      const std::string what = absl::StrJoin(missing, " and ");
      if (cell_->validation.require_limits) {
        return Error(require_limits_, "validation.require_limits",
                     absl::StrCat("is set, but robot.joints gives ", what));
      }
      const RobotModelOptions defaults;
      std::vector<std::string> used;
      if (!no_acceleration.empty()) {
        used.push_back(absl::StrFormat("%.0f deg/s^2 (%g rad/s^2)",
                                       defaults.default_acceleration / kDegToRad,
                                       defaults.default_acceleration));
      }
      if (!no_jerk.empty()) {
        used.push_back(absl::StrFormat("%.0f deg/s^3 (%g rad/s^3)",
                                       defaults.default_jerk / kDegToRad, defaults.default_jerk));
      }
      cell_->warnings.push_back(absl::StrCat(
          "default joint limits: robot.joints gives ", what, "; the defaults ",
          absl::StrJoin(used, " and "),
          " are used, which are not the robot's (set validation.require_limits to refuse such "
          "a cell)"));
    }
    if (!estimated_limits_.empty()) {
      cell_->warnings.push_back(
          absl::StrCat("estimated joint limits: the accelerations and jerks of robot.joints are "
                       "estimates, not the robot maker's data (robot.estimated_limits: ",
                       estimated_limits_, ")"));
    }
    return absl::OkStatus();
  }

  absl::Status LoadPackages(const YAML::Node& packages) {
    if (absl::Status s = ExpectMap(packages, "robot.packages"); !s.ok()) return s;
    for (auto it = packages.begin(); it != packages.end(); ++it) {
      const YAML::Node key = it->first;
      std::string name;
      if (absl::Status s = String(key, "robot.packages", &name); !s.ok()) return s;
      const std::string path = Join("robot.packages", name);
      if (name.empty() || name.find('/') != std::string::npos) {
        return Error(key, path, "is not a valid package name");
      }
      if (cell_->packages.count(name) != 0) return Error(key, path, "is given twice");
      std::string folder;
      if (absl::Status s = String(it->second, path, &folder); !s.ok()) return s;
      if (folder.empty()) return Error(it->second, path, "must not be empty");
      fs::path absolute(folder);
      if (absolute.is_relative()) absolute = fs::path(cell_->directory) / absolute;
      absolute = absolute.lexically_normal();
      if (!IsDirectory(absolute)) {
        return NotFound(it->second, path, absl::StrCat("folder not found: ", Quote(folder)));
      }
      std::string normalized = absolute.string();
      while (normalized.size() > 1 && normalized.back() == '/') normalized.pop_back();
      cell_->packages[name] = normalized;
    }
    return absl::OkStatus();
  }

  absl::Status LoadJoints(const YAML::Node& joints) {
    if (absl::Status s = ExpectMap(joints, "robot.joints"); !s.ok()) return s;
    std::set<std::string> seen;
    for (auto it = joints.begin(); it != joints.end(); ++it) {
      const YAML::Node key = it->first;
      std::string name;
      if (absl::Status s = String(key, "robot.joints", &name); !s.ok()) return s;
      const std::string path = Join("robot.joints", name);
      if (!seen.insert(name).second) return Error(key, path, "is given twice");
      int index = -1;
      std::vector<std::string> names;
      for (int i = 0; i < kDof; ++i) {
        names.push_back(cell_->robot.joints()[i].name);
        if (names.back() == name) index = i;
      }
      if (index < 0) {
        return Error(key, path,
                     absl::StrCat("is not a joint of the robot's chain in ",
                                  fs::path(cell_->urdf).filename().string(),
                                  " (joints: ", absl::StrJoin(names, ", "), ")"));
      }
      const YAML::Node limits = it->second;
      if (absl::Status s = ExpectMap(limits, path); !s.ok()) return s;
      if (absl::Status s = CheckKeys(
              limits, path, {"acceleration_deg_per_s2", "jerk_deg_per_s3", "position_margin_deg"});
          !s.ok()) {
        return s;
      }
      if (const YAML::Node n = limits["position_margin_deg"]) {
        double margin = 0;
        if (absl::Status s = InRange(n, Join(path, "position_margin_deg"), kPositionMarginRange,
                                     kUnitDeg, &margin);
            !s.ok()) {
          return s;
        }
        joint_position_margins_[index] = margin * kDegToRad;
      }
      const JointLimits& current = cell_->robot.joints()[index].limits;
      double acceleration = current.acceleration, jerk = current.jerk;
      if (const YAML::Node n = limits["acceleration_deg_per_s2"]) {
        if (absl::Status s = InRange(n, Join(path, "acceleration_deg_per_s2"),
                                     kJointAccelerationRange, kUnitDegPerS2, &acceleration);
            !s.ok()) {
          return s;
        }
        acceleration *= kDegToRad;
        acceleration_given_[index] = true;
      }
      if (const YAML::Node n = limits["jerk_deg_per_s3"]) {
        if (absl::Status s =
                InRange(n, Join(path, "jerk_deg_per_s3"), kJointJerkRange, kUnitDegPerS3, &jerk);
            !s.ok()) {
          return s;
        }
        jerk *= kDegToRad;
        jerk_given_[index] = true;
      }
      cell_->robot.SetDynamicLimits(index, acceleration, jerk);
    }
    return absl::OkStatus();
  }

  absl::Status LoadTool(const YAML::Node& tool) {
    if (absl::Status s = ExpectMap(tool, "tool"); !s.ok()) return s;
    if (absl::Status s = CheckKeys(tool, "tool", {"name", "tcp", "parts"}); !s.ok()) return s;
    Tool& out = cell_->tool;
    if (absl::Status s = RequiredString(tool, "name", "tool.name", &out.name); !s.ok()) return s;
    if (out.name.empty()) return Error(tool["name"], "tool.name", "must not be empty");
    const YAML::Node tcp = tool["tcp"];
    if (!tcp) return Error(tool, "", "missing required key 'tool.tcp'");
    if (absl::Status s = Placement(tcp, "tool.tcp", &out.X_FT); !s.ok()) return s;
    const YAML::Node parts = tool["parts"];
    if (!parts) return absl::OkStatus();
    if (!parts.IsSequence()) {
      return Error(parts, "tool.parts", absl::StrCat("must be a list, got ", TypeName(parts)));
    }
    std::set<std::string> names;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const YAML::Node part = parts[i];
      const std::string path = absl::StrCat("tool.parts[", i, "]");
      if (absl::Status s = ExpectMap(part, path); !s.ok()) return s;
      if (absl::Status s =
              CheckKeys(part, path, {"name", "mesh", "role", "length_unit", "placement"});
          !s.ok()) {
        return s;
      }
      ToolPart tool_part;
      if (absl::Status s = RequiredString(part, "name", path + ".name", &tool_part.name); !s.ok()) {
        return s;
      }
      if (tool_part.name.empty()) return Error(part["name"], path + ".name", "must not be empty");
      if (!names.insert(tool_part.name).second) {
        return Error(part["name"], path + ".name",
                     absl::StrCat("is not unique: ", Quote(tool_part.name)));
      }
      std::string role;
      if (absl::Status s = RequiredString(part, "role", path + ".role", &role); !s.ok()) return s;
      if (role == "holder") {
        tool_part.role = ToolPartRole::kHolder;
      } else if (role == "cutter") {
        tool_part.role = ToolPartRole::kCutter;
      } else {
        return Error(part["role"], path + ".role",
                     absl::StrCat("must be 'holder' or 'cutter', got ", Quote(role)));
      }
      const YAML::Node mesh = part["mesh"];
      if (!mesh) return Error(part, "", absl::StrCat("missing required key '", path, ".mesh'"));
      if (absl::Status s = ExistingFile(mesh, path + ".mesh", &tool_part.mesh); !s.ok()) return s;
      if (absl::Status s = MeshUnitAndPlacement(part, path, &tool_part.length_unit,
                                                &tool_part.length_unit_given, &tool_part.X_FP);
          !s.ok()) {
        return s;
      }
      out.parts.push_back(std::move(tool_part));
    }
    return absl::OkStatus();
  }

  // Where a body's shape goes (a workpiece's or a fixture's fields).
  struct ShapeFields {
    FixtureShape* shape;
    std::string* mesh;
    Vector3* size;
    double* radius;
    double* length;
  };

  // Exactly one of mesh:, box: {size_mm}, cylinder: {radius_mm, length_mm} or
  // sphere: {radius_mm} of `entry` (at `path`); length_unit only with a mesh. Primitive sizes
  // in [0.001, 200000] mm, stored in metres.
  absl::Status Shape(const YAML::Node& entry, const std::string& path, const ShapeFields& out) {
    int shapes = 0;
    for (const char* key : {"mesh", "box", "cylinder", "sphere"}) shapes += entry[key] ? 1 : 0;
    if (shapes != 1) {
      return Error(entry, path,
                   absl::StrCat("must have exactly one of 'mesh', 'box', 'cylinder', 'sphere', "
                                "got ",
                                shapes));
    }
    if (entry["length_unit"] && !entry["mesh"]) {
      return Error(entry["length_unit"], Join(path, "length_unit"), "applies only to a mesh");
    }
    if (const YAML::Node mesh = entry["mesh"]) {
      *out.shape = FixtureShape::kMesh;
      if (absl::Status s = ExistingFile(mesh, path + ".mesh", out.mesh); !s.ok()) return s;
    } else if (const YAML::Node box = entry["box"]) {
      *out.shape = FixtureShape::kBox;
      const std::string box_path = path + ".box";
      if (absl::Status s = ExpectMap(box, box_path); !s.ok()) return s;
      if (absl::Status s = CheckKeys(box, box_path, {"size_mm"}); !s.ok()) return s;
      const YAML::Node size = box["size_mm"];
      if (!size) {
        return Error(box, "", absl::StrCat("missing required key '", box_path, ".size_mm'"));
      }
      if (absl::Status s = Vector(size, box_path + ".size_mm", out.size); !s.ok()) return s;
      for (int k = 0; k < 3; ++k) {
        if (!((*out.size)[k] > 0)) {
          return Error(size, box_path + ".size_mm",
                       absl::StrCat("must be > 0 in x, y and z, got ", (*out.size)[k], " in ",
                                    std::string(1, "xyz"[k])));
        }
        if (std::string v = RangeViolation((*out.size)[k], kPrimitiveSizeRange, kUnitMm);
            !v.empty()) {
          return Error(size[k], absl::StrCat(box_path, ".size_mm[", k, "]"), v);
        }
      }
      *out.size *= kMmToM;
    } else if (const YAML::Node cylinder = entry["cylinder"]) {
      *out.shape = FixtureShape::kCylinder;
      const std::string cylinder_path = path + ".cylinder";
      if (absl::Status s = ExpectMap(cylinder, cylinder_path); !s.ok()) return s;
      if (absl::Status s = CheckKeys(cylinder, cylinder_path, {"radius_mm", "length_mm"});
          !s.ok()) {
        return s;
      }
      for (const auto& [key, target] :
           {std::pair{"radius_mm", out.radius}, std::pair{"length_mm", out.length}}) {
        const YAML::Node n = cylinder[key];
        if (!n) {
          return Error(cylinder, "",
                       absl::StrCat("missing required key '", cylinder_path, ".", key, "'"));
        }
        if (absl::Status s =
                InRange(n, Join(cylinder_path, key), kPrimitiveSizeRange, kUnitMm, target);
            !s.ok()) {
          return s;
        }
        *target *= kMmToM;
      }
    } else {
      const YAML::Node sphere = entry["sphere"];
      *out.shape = FixtureShape::kSphere;
      const std::string sphere_path = path + ".sphere";
      if (absl::Status s = ExpectMap(sphere, sphere_path); !s.ok()) return s;
      if (absl::Status s = CheckKeys(sphere, sphere_path, {"radius_mm"}); !s.ok()) return s;
      const YAML::Node n = sphere["radius_mm"];
      if (!n) {
        return Error(sphere, "",
                     absl::StrCat("missing required key '", sphere_path, ".radius_mm'"));
      }
      if (absl::Status s =
              InRange(n, sphere_path + ".radius_mm", kPrimitiveSizeRange, kUnitMm, out.radius);
          !s.ok()) {
        return s;
      }
      *out.radius *= kMmToM;
    }
    return absl::OkStatus();
  }

  absl::Status LoadWorkpiece(const YAML::Node& node) {
    if (absl::Status s = ExpectMap(node, "workpiece"); !s.ok()) return s;
    if (absl::Status s =
            CheckKeys(node, "workpiece",
                      {"name", "mesh", "length_unit", "box", "cylinder", "sphere", "placement"});
        !s.ok()) {
      return s;
    }
    Workpiece& out = cell_->workpiece;
    if (absl::Status s = RequiredString(node, "name", "workpiece.name", &out.name); !s.ok()) {
      return s;
    }
    if (out.name.empty()) return Error(node["name"], "workpiece.name", "must not be empty");
    if (absl::Status s =
            Shape(node, "workpiece", {&out.shape, &out.mesh, &out.size, &out.radius, &out.length});
        !s.ok()) {
      return s;
    }
    return MeshUnitAndPlacement(node, "workpiece", &out.length_unit, &out.length_unit_given,
                                &out.X_WP);
  }

  absl::Status LoadFixtures(const YAML::Node& fixtures) {
    if (!fixtures.IsSequence()) {
      return Error(fixtures, "fixtures", absl::StrCat("must be a list, got ", TypeName(fixtures)));
    }
    std::set<std::string> names;
    for (std::size_t i = 0; i < fixtures.size(); ++i) {
      const YAML::Node entry = fixtures[i];
      const std::string path = absl::StrCat("fixtures[", i, "]");
      if (absl::Status s = ExpectMap(entry, path); !s.ok()) return s;
      if (absl::Status s =
              CheckKeys(entry, path,
                        {"name", "mesh", "length_unit", "box", "cylinder", "sphere", "placement"});
          !s.ok()) {
        return s;
      }
      Fixture fixture;
      if (absl::Status s = RequiredString(entry, "name", path + ".name", &fixture.name); !s.ok()) {
        return s;
      }
      if (fixture.name.empty()) return Error(entry["name"], path + ".name", "must not be empty");
      if (!names.insert(fixture.name).second) {
        return Error(entry["name"], path + ".name",
                     absl::StrCat("is not unique: ", Quote(fixture.name)));
      }
      if (absl::Status s = Shape(
              entry, path,
              {&fixture.shape, &fixture.mesh, &fixture.size, &fixture.radius, &fixture.length});
          !s.ok()) {
        return s;
      }
      if (absl::Status s = MeshUnitAndPlacement(entry, path, &fixture.length_unit,
                                                &fixture.length_unit_given, &fixture.X_WF);
          !s.ok()) {
        return s;
      }
      cell_->fixtures.push_back(std::move(fixture));
    }
    return absl::OkStatus();
  }

  absl::Status LoadEnvironment(const YAML::Node& node) {
    if (absl::Status s = ExpectMap(node, "environment"); !s.ok()) return s;
    if (absl::Status s = CheckKeys(node, "environment", {"octomap", "placement"}); !s.ok()) {
      return s;
    }
    const YAML::Node octomap = node["octomap"];
    if (!octomap) return Error(node, "", "missing required key 'environment.octomap'");
    std::string file;
    if (absl::Status s = String(octomap, "environment.octomap", &file); !s.ok()) return s;
    const std::string extension = fs::path(file).extension().string();
    if (extension != ".bt" && extension != ".ot") {
      return Error(octomap, "environment.octomap",
                   absl::StrCat("must be an OctoMap file (.bt or .ot), got ", Quote(file)));
    }
    if (absl::Status s = ExistingFile(octomap, "environment.octomap", &cell_->environment.octomap);
        !s.ok()) {
      return s;
    }
    if (const YAML::Node placement = node["placement"]) {
      return Placement(placement, "environment.placement", &cell_->environment.X_WO);
    }
    return absl::OkStatus();
  }

  absl::Status LoadValidation(const YAML::Node& node) {
    if (absl::Status s = ExpectMap(node, "validation"); !s.ok()) return s;
    struct Field {
      const char* key;
      InputRange range;
      InputUnit unit;
      double* target;
    };
    ValidationSettings& v = cell_->validation;
    const Field fields[] = {
        {"wrist_singularity_deg", kSingularityAngleRange, kUnitDeg, &v.wrist_singularity},
        {"shoulder_singularity_mm", kShoulderSingularityRange, kUnitMm, &v.shoulder_singularity},
        {"elbow_singularity_deg", kSingularityAngleRange, kUnitDeg, &v.elbow_singularity},
        {"min_singular_value", kSingularValueRange, kUnitNone, &v.min_singular_value},
        {"position_margin_deg", kPositionMarginRange, kUnitDeg, &v.position_margin},
        {"clearance_horizon_mm", kClearanceHorizonRange, kUnitMm, &v.clearance_horizons.cell},
        {"self_clearance_horizon_mm", kClearanceHorizonRange, kUnitMm,
         &v.clearance_horizons.self},
    };
    if (absl::Status s =
            CheckKeys(node, "validation",
                      {"wrist_singularity_deg", "shoulder_singularity_mm", "elbow_singularity_deg",
                       "min_singular_value", "position_margin_deg", "require_limits",
                       "clearance_horizon_mm", "self_clearance_horizon_mm"});
        !s.ok()) {
      return s;
    }
    if (const YAML::Node n = node["require_limits"]) {
      if (absl::Status s = Bool(n, "validation.require_limits", &v.require_limits); !s.ok()) {
        return s;
      }
      require_limits_ = n;
    }
    for (const Field& field : fields) {
      const YAML::Node n = node[field.key];
      if (!n) continue;
      double value = 0;
      if (absl::Status s =
              InRange(n, Join("validation", field.key), field.range, field.unit, &value);
          !s.ok()) {
        return s;
      }
      *field.target = value * field.unit.si_per_unit;
    }
    return absl::OkStatus();
  }

  absl::Status LoadAllowedCollisions(const YAML::Node& pairs) {
    if (!pairs.IsSequence()) {
      return Error(pairs, "allowed_collisions",
                   absl::StrCat("must be a list of [body_a, body_b] pairs, got ", TypeName(pairs)));
    }
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const YAML::Node pair = pairs[i];
      const std::string path = absl::StrCat("allowed_collisions[", i, "]");
      if (!pair.IsSequence() || pair.size() != 2) {
        return Error(pair, path,
                     absl::StrCat("must be a pair [body_a, body_b], got ",
                                  pair.IsSequence() ? absl::StrCat("a list of ", pair.size())
                                                    : TypeName(pair)));
      }
      AllowedCollision allowed;
      allowed.line = LineOf(pair);
      if (absl::Status s = String(pair[0], path + "[0]", &allowed.body_a); !s.ok()) return s;
      if (absl::Status s = String(pair[1], path + "[1]", &allowed.body_b); !s.ok()) return s;
      cell_->allowed_collisions.push_back(std::move(allowed));
    }
    // The names must be bodies of the cell (as BuildScene names them).
    return internal::CheckAllowedCollisions(*cell_);
  }

  absl::Status LoadMotion(const YAML::Node& motion) {
    if (absl::Status s = ExpectMap(motion, "motion"); !s.ok()) return s;
    struct Field {
      const char* key;
      InputRange range;
      InputUnit unit;
      double* target;
    };
    MotionOptions& m = cell_->motion;
    const Field fields[] = {
        {"feed_mm_per_s", kFeedRange, kUnitMmPerS, &m.feed},
        {"tolerance_mm", kToleranceRange, kUnitMm, &m.tolerance},
        {"angular_tolerance_deg", kAngularToleranceRange, kUnitDeg, &m.angular_tolerance},
        {"angular_feed_deg_per_s", kAngularFeedRange, kUnitDegPerS, &m.angular_feed},
        {"path_acceleration_mm_per_s2", kPathAccelerationRange, kUnitMmPerS2, &m.path_acceleration},
        {"path_jerk_mm_per_s3", kPathJerkRange, kUnitMmPerS3, &m.path_jerk},
        {"angular_acceleration_deg_per_s2", kAngularAccelerationRange, kUnitDegPerS2,
         &m.angular_acceleration},
        {"angular_jerk_deg_per_s3", kAngularJerkRange, kUnitDegPerS3, &m.angular_jerk},
        {"period_s", kPeriodRange, kUnitS, &m.period},
    };
    if (absl::Status s = CheckKeys(
            motion, "motion",
            {"feed_mm_per_s", "tolerance_mm", "angular_tolerance_deg", "angular_feed_deg_per_s",
             "path_acceleration_mm_per_s2", "path_jerk_mm_per_s3",
             "angular_acceleration_deg_per_s2", "angular_jerk_deg_per_s3", "period_s"});
        !s.ok()) {
      return s;
    }
    for (const Field& field : fields) {
      const YAML::Node node = motion[field.key];
      if (!node) continue;
      double value = 0;
      if (absl::Status s =
              InRange(node, Join("motion", field.key), field.range, field.unit, &value);
          !s.ok()) {
        return s;
      }
      *field.target = value * field.unit.si_per_unit;
    }
    return absl::OkStatus();
  }

  absl::Status LoadToolpaths(const YAML::Node& toolpaths) {
    if (!toolpaths.IsSequence()) {
      return Error(toolpaths, "toolpaths",
                   absl::StrCat("must be a list, got ", TypeName(toolpaths)));
    }
    std::set<std::string> names;
    for (std::size_t i = 0; i < toolpaths.size(); ++i) {
      const YAML::Node entry = toolpaths[i];
      const std::string path = absl::StrCat("toolpaths[", i, "]");
      if (absl::Status s = ExpectMap(entry, path); !s.ok()) return s;
      if (absl::Status s = CheckKeys(entry, path, {"name", "file", "description"}); !s.ok()) {
        return s;
      }
      CellToolpath toolpath;
      if (absl::Status s = RequiredString(entry, "name", path + ".name", &toolpath.name); !s.ok()) {
        return s;
      }
      if (toolpath.name.empty()) return Error(entry["name"], path + ".name", "must not be empty");
      if (!names.insert(toolpath.name).second) {
        return Error(entry["name"], path + ".name",
                     absl::StrCat("is not unique: ", Quote(toolpath.name)));
      }
      if (absl::Status s =
              OptionalString(entry, "description", path + ".description", &toolpath.description);
          !s.ok()) {
        return s;
      }
      const YAML::Node file = entry["file"];
      if (!file) return Error(entry, "", absl::StrCat("missing required key '", path, ".file'"));
      if (absl::Status s = ExistingFile(file, path + ".file", &toolpath.file); !s.ok()) return s;
      cell_->toolpaths.push_back(std::move(toolpath));
    }
    return absl::OkStatus();
  }

  Cell* cell_;
  std::vector<std::string>* files_read_;
  std::array<std::optional<double>, kDof> joint_position_margins_;  // [rad] where given
  std::array<bool, kDof> acceleration_given_{}, jerk_given_{};      // in robot.joints
  std::string estimated_limits_;                                    // robot.estimated_limits
  YAML::Node require_limits_;  // validation.require_limits, for its line
};

}  // namespace

absl::StatusOr<std::string> ResolveUri(const Cell& cell, const std::string& uri) {
  if (uri.empty()) return absl::InvalidArgumentError("empty file name or URI");
  constexpr std::string_view kPackage = "package://";
  constexpr std::string_view kFile = "file://";
  fs::path path;
  if (uri.rfind(kPackage, 0) == 0) {
    const std::string rest = uri.substr(kPackage.size());
    const std::size_t slash = rest.find('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == rest.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat("malformed package URI ", Quote(uri), ": expected package://<name>/<path>"));
    }
    const std::string name = rest.substr(0, slash);
    const auto package = cell.packages.find(name);
    if (package == cell.packages.end()) {
      std::vector<std::string> known;
      for (const auto& [key, unused] : cell.packages) known.push_back(key);
      return absl::NotFoundError(
          absl::StrCat("unknown package '", name, "' in ", Quote(uri),
                       " (packages: ", known.empty() ? "none" : absl::StrJoin(known, ", "), ")"));
    }
    path = fs::path(package->second) / rest.substr(slash + 1);
  } else if (uri.rfind(kFile, 0) == 0) {
    path = uri.substr(kFile.size());
    if (path.is_relative()) path = fs::path(cell.directory) / path;
  } else if (const std::size_t scheme = uri.find("://");
             scheme != std::string::npos && uri.find('/') > scheme) {
    return absl::InvalidArgumentError(absl::StrCat("unsupported URI scheme in ", Quote(uri),
                                                   " (use package://, file:// or a path)"));
  } else {
    path = uri;
    if (path.is_relative()) path = fs::path(cell.directory) / path;
  }
  return path.lexically_normal().string();
}

absl::StatusOr<Cell> LoadCell(const std::string& directory) { return LoadCell(directory, {}); }

absl::StatusOr<Cell> LoadCell(const std::string& directory, const CellLoadOptions& options) {
  // Every file reference, then the caller's list without repeats.
  std::vector<std::string> files;
  struct Report {
    std::vector<std::string>* files;
    std::vector<std::string>* out;
    ~Report() {
      if (out == nullptr) return;
      for (std::string& f : *files) {
        if (std::find(out->begin(), out->end(), f) == out->end()) out->push_back(std::move(f));
      }
    }
  } report{&files, options.files_read};
  if (directory.empty()) return absl::InvalidArgumentError("cell folder is empty");
  std::error_code error;
  fs::path folder = fs::absolute(fs::path(directory), error);
  if (error) return absl::InvalidArgumentError(absl::StrCat("bad cell folder ", Quote(directory)));
  folder = folder.lexically_normal();
  if (!folder.has_filename()) folder = folder.parent_path();
  const std::string cell_name = folder.filename().string();
  if (!IsDirectory(folder)) {
    return absl::NotFoundError(absl::StrCat("cell folder ", Quote(cell_name), " not found"));
  }
  const fs::path file = folder / kCellFile;
  files.push_back(file.string());
  if (!IsFile(file)) {
    return absl::NotFoundError(
        absl::StrCat(kCellFile, " not found in cell folder ", Quote(cell_name)));
  }
  const std::uintmax_t size = fs::file_size(file, error);
  if (!error && size > kMaxCellFileBytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        kCellFile, ": is ", size, " bytes, more than the limit of ", kMaxCellFileBytes, " bytes"));
  }
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in && !in.eof()) return absl::DataLossError(absl::StrCat(kCellFile, ": read error"));

  Cell cell;
  cell.directory = folder.string();
  try {
    const YAML::Node root = YAML::Load(text.str());
    if (absl::Status status = CellLoader(&cell, &files).Load(root); !status.ok()) return status;
  } catch (const YAML::Exception& e) {
    // e.msg without yaml-cpp's own "line x, column y:" prefix, which e.mark carries.
    const std::string where = e.mark.is_null() ? absl::StrCat(kCellFile, ": ")
                                               : absl::StrCat(kCellFile, ":", e.mark.line + 1, ":",
                                                              e.mark.column + 1, ": ");
    return absl::InvalidArgumentError(absl::StrCat(where, "invalid YAML: ", e.msg));
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat(kCellFile, ": unexpected error: ", e.what()));
  }
  return cell;
}

ValidationOptions ToValidationOptions(const ValidationSettings& v) {
  ValidationOptions options;
  options.position_margins = v.joint_position_margins;
  options.wrist_singularity = v.wrist_singularity;
  options.shoulder_singularity = v.shoulder_singularity;
  options.elbow_singularity = v.elbow_singularity;
  options.min_singular_value = v.min_singular_value;
  options.clearance = v.clearance;
  options.clearance_horizons = v.clearance_horizons;
  return options;
}

}  // namespace cellpath::core
