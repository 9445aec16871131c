#include "core/robot/robot_model.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <exception>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

#include <console_bridge/console.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/common/input_ranges.h"

namespace cellpath::core {

namespace {

constexpr double kPi = std::numbers::pi;
// Position range given to continuous joints: two turns each way, so that the IK's 2π copies
// stay finite (and fit IkSolutions) while a path may still wind a joint twice around.
constexpr double kContinuousLimit = 4.0 * kPi;
// Largest |multiplier| of a <mimic> accepted: real levers and fingers use ±1 or a ratio near
// it; a larger one is a typo (and would make the collision bounds loose).
constexpr double kMaxMimicMultiplier = 100.0;

// Collects urdfdom's error messages (it reports through console_bridge, not through its
// return value) so that a parse failure can say why.
class CapturingOutputHandler final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR) return;
    if (!errors_.empty()) errors_ += "; ";
    errors_ += text;
  }
  const std::string& errors() const { return errors_; }

 private:
  std::string errors_;
};

// console_bridge's handler is global state: one parse at a time swaps it.
std::mutex& ParseMutex() {
  static std::mutex mutex;
  return mutex;
}

Isometry3 ToIsometry(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  Isometry3 X = Isometry3::Identity();
  X.linear() = Quaternion(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  X.translation() = Vector3(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

bool IsMimic(const urdf::Joint& joint) {
  return joint.mimic != nullptr && !joint.mimic->joint_name.empty();
}

bool IsRevolute(const urdf::Joint& joint) {
  return (joint.type == urdf::Joint::REVOLUTE || joint.type == urdf::Joint::CONTINUOUS) &&
         !IsMimic(joint);
}

// Joints that move the chain and are not revolute (mimic joints are treated as fixed).
bool IsOtherMovable(const urdf::Joint& joint) {
  if (IsMimic(joint)) return false;
  return joint.type == urdf::Joint::PRISMATIC || joint.type == urdf::Joint::FLOATING ||
         joint.type == urdf::Joint::PLANAR;
}

const char* TypeName(const urdf::Joint& joint) {
  switch (joint.type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

// A rotation whose third column is the unit vector `axis`, exact (a signed permutation) when
// the axis is a coordinate axis, as nearly every URDF has.
Matrix3 AlignZTo(const Vector3& axis) {
  int least = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(axis[k]) < std::abs(axis[least])) least = k;
  }
  Vector3 x = Vector3::Unit(least) - axis[least] * axis;
  x.normalize();
  Matrix3 A;
  A.col(0) = x;
  A.col(1) = axis.cross(x);
  A.col(2) = axis;
  return A;
}

// A position (an `<origin xyz>`) within the coordinate range and a finite rotation, or why
// not, naming `what`.
std::string PoseViolation(const urdf::Pose& pose, const std::string& what) {
  const urdf::Vector3& p = pose.position;
  const double xyz[3] = {p.x, p.y, p.z};
  for (int k = 0; k < 3; ++k) {
    if (std::string v = RangeViolation(xyz[k], kCoordinateRange, kUnitM); !v.empty()) {
      return absl::StrCat(what, " <origin xyz> ", std::string(1, "xyz"[k]), " ", v);
    }
  }
  const urdf::Rotation& r = pose.rotation;
  const double norm = std::sqrt(r.w * r.w + r.x * r.x + r.y * r.y + r.z * r.z);
  if (!(std::isfinite(norm) && norm > 0.5)) {
    return absl::StrCat(what, " <origin rpy> is not a finite rotation");
  }
  return "";
}

// The <collision> elements of `link` as data. urdfdom keeps them all in collision_array
// (`collision` is its first element); an element without usable geometry is an error, and
// every size, radius, length and scale is within its range (core/common/input_ranges.h).
absl::Status CollectCollisions(const urdf::Link& link, const std::string& where,
                               std::vector<CollisionGeometry>* out) {
  std::vector<urdf::CollisionSharedPtr> elements = link.collision_array;
  if (elements.empty() && link.collision != nullptr) elements.push_back(link.collision);
  for (std::size_t i = 0; i < elements.size(); ++i) {
    const std::string element =
        absl::StrCat(where, ": link '", link.name, "' <collision> #", i + 1);
    const urdf::Collision* collision = elements[i].get();
    if (collision == nullptr || collision->geometry == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat(element, " has no geometry"));
    }
    if (std::string v = PoseViolation(collision->origin, element); !v.empty()) {
      return absl::InvalidArgumentError(v);
    }
    CollisionGeometry geometry;
    geometry.X_LG = ToIsometry(collision->origin);
    const urdf::Geometry& shape = *collision->geometry;
    // "<element> has a <what> that <violation>", or OK.
    const auto size = [&](double value, const char* what) -> absl::Status {
      std::string v = RangeViolation(value, kPrimitiveSizeRange, kUnitM);
      if (v.empty()) return absl::OkStatus();
      return absl::InvalidArgumentError(absl::StrCat(element, " has a ", what, " that ", v));
    };
    switch (shape.type) {
      case urdf::Geometry::MESH: {
        const auto& mesh = static_cast<const urdf::Mesh&>(shape);
        geometry.type = CollisionGeometry::Type::kMesh;
        geometry.filename = mesh.filename;
        geometry.scale = Vector3(mesh.scale.x, mesh.scale.y, mesh.scale.z);
        if (geometry.filename.empty()) {
          return absl::InvalidArgumentError(absl::StrCat(element, " has an empty mesh filename"));
        }
        if (!geometry.scale.allFinite() || (geometry.scale.array() == 0).any()) {
          return absl::InvalidArgumentError(
              absl::StrCat(element, " has a mesh scale that is zero or not finite"));
        }
        for (int k = 0; k < 3; ++k) {
          // A negative factor mirrors the mesh; its magnitude is a scale like any other.
          if (std::string v =
                  RangeViolation(std::abs(geometry.scale[k]), kMeshScaleRange, kUnitNone);
              !v.empty()) {
            return absl::InvalidArgumentError(absl::StrCat(
                element, " has a mesh scale whose ", std::string(1, "xyz"[k]), " magnitude ", v));
          }
        }
        break;
      }
      case urdf::Geometry::BOX: {
        const auto& box = static_cast<const urdf::Box&>(shape);
        geometry.type = CollisionGeometry::Type::kBox;
        geometry.size = Vector3(box.dim.x, box.dim.y, box.dim.z);
        const auto positive = [](double value) { return value > 0 && std::isfinite(value); };
        if (!positive(box.dim.x) || !positive(box.dim.y) || !positive(box.dim.z)) {
          return absl::InvalidArgumentError(
              absl::StrCat(element, " has a box size that is not > 0: ", box.dim.x, " ", box.dim.y,
                           " ", box.dim.z, " m"));
        }
        for (const auto& [value, what] :
             {std::pair{box.dim.x, "box size x"}, std::pair{box.dim.y, "box size y"},
              std::pair{box.dim.z, "box size z"}}) {
          if (absl::Status s = size(value, what); !s.ok()) return s;
        }
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& cylinder = static_cast<const urdf::Cylinder&>(shape);
        geometry.type = CollisionGeometry::Type::kCylinder;
        geometry.radius = cylinder.radius;
        geometry.length = cylinder.length;
        if (absl::Status s = size(cylinder.radius, "cylinder radius"); !s.ok()) return s;
        if (absl::Status s = size(cylinder.length, "cylinder length"); !s.ok()) return s;
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto& sphere = static_cast<const urdf::Sphere&>(shape);
        geometry.type = CollisionGeometry::Type::kSphere;
        geometry.radius = sphere.radius;
        if (absl::Status s = size(sphere.radius, "sphere radius"); !s.ok()) return s;
        break;
      }
      default:
        return absl::InvalidArgumentError(absl::StrCat(element, " has an unknown geometry type"));
    }
    out->push_back(std::move(geometry));
  }
  return absl::OkStatus();
}

// ---- the URDF text, before and beside urdfdom ------------------------------------------

// What the XML text of a URDF holds, read by a scanner that does not recurse: the nesting
// depth is checked before TinyXML 2.6 (which urdfdom uses, and which recurses once per
// level) sees the text, and the <collision> elements are counted because urdfdom drops one
// it cannot read (an unknown or empty <geometry>, a size that is not a number) without
// failing the model.
struct XmlElement {
  std::string name;
  std::string name_attribute;  // its name="..." (empty when absent)
  int parent = -1;             // index of the enclosing element, −1 for the root
  int line = 0;
  std::vector<int> children;
};

struct XmlScan {
  std::vector<XmlElement> elements;
  bool complete = false;  // the scan reached the end of well-formed text
};

// Scans `xml`. An element nested deeper than kMaxUrdfDepth is an error (naming its line);
// text the scanner cannot follow leaves scan->complete false (urdfdom then says what is
// wrong with it).
absl::Status ScanXml(std::string_view xml, const std::string& where, XmlScan* scan) {
  std::vector<int> open;  // the elements enclosing the position
  int line = 1;
  std::size_t i = 0;
  const std::size_t n = xml.size();
  const auto advance_to = [&](std::size_t end) {  // to `end`, counting lines
    for (; i < end && i < n; ++i) line += xml[i] == '\n' ? 1 : 0;
  };
  const auto skip_past = [&](std::string_view marker) {  // false when not found
    const std::size_t at = xml.find(marker, i);
    if (at == std::string_view::npos) return false;
    advance_to(at + marker.size());
    return true;
  };
  while (true) {
    const std::size_t lt = xml.find('<', i);
    if (lt == std::string_view::npos) break;
    advance_to(lt);
    const std::string_view rest = xml.substr(i);
    if (rest.substr(0, 4) == "<!--") {
      if (!skip_past("-->")) return absl::OkStatus();
      continue;
    }
    if (rest.substr(0, 2) == "<?") {
      if (!skip_past("?>")) return absl::OkStatus();
      continue;
    }
    if (rest.substr(0, 9) == "<![CDATA[") {
      if (!skip_past("]]>")) return absl::OkStatus();
      continue;
    }
    if (rest.substr(0, 2) == "<!") {  // DOCTYPE and the like, with an internal subset
      const std::size_t bracket = rest.find('['), close = rest.find('>');
      if (close == std::string_view::npos) return absl::OkStatus();
      if (bracket != std::string_view::npos && bracket < close) {
        if (!skip_past("]>")) return absl::OkStatus();
      } else {
        advance_to(i + close + 1);
      }
      continue;
    }
    if (rest.substr(0, 2) == "</") {
      if (open.empty()) return absl::OkStatus();
      open.pop_back();
      const std::size_t close = rest.find('>');
      if (close == std::string_view::npos) return absl::OkStatus();
      advance_to(i + close + 1);
      continue;
    }
    // A start tag: its name, then attributes (quoted values may hold '>' and '/') to '>'.
    XmlElement element;
    element.line = line;
    element.parent = open.empty() ? -1 : open.back();
    std::size_t k = i + 1;
    while (k < n && xml[k] != ' ' && xml[k] != '\t' && xml[k] != '\n' && xml[k] != '\r' &&
           xml[k] != '/' && xml[k] != '>') {
      ++k;
    }
    element.name = std::string(xml.substr(i + 1, k - i - 1));
    if (element.name.empty()) return absl::OkStatus();
    bool self_closing = false, closed = false;
    while (k < n) {
      const char c = xml[k];
      if (c == '>') {
        closed = true;
        break;
      }
      if (c == '/' && k + 1 < n && xml[k + 1] == '>') {
        self_closing = closed = true;
        ++k;
        break;
      }
      if (c == '"' || c == '\'') {
        const std::size_t end = xml.find(c, k + 1);
        if (end == std::string_view::npos) return absl::OkStatus();
        // name="value": the attribute's name ends at the '=' before the quote.
        std::size_t eq = k;
        while (eq > i && (xml[eq - 1] == ' ' || xml[eq - 1] == '\t')) --eq;
        if (eq > i && xml[eq - 1] == '=') {
          std::size_t name_end = eq - 1;
          while (name_end > i && (xml[name_end - 1] == ' ' || xml[name_end - 1] == '\t')) {
            --name_end;
          }
          std::size_t name_begin = name_end;
          while (name_begin > i && xml[name_begin - 1] != ' ' && xml[name_begin - 1] != '\t' &&
                 xml[name_begin - 1] != '\n' && xml[name_begin - 1] != '\r') {
            --name_begin;
          }
          if (xml.substr(name_begin, name_end - name_begin) == "name") {
            element.name_attribute = std::string(xml.substr(k + 1, end - k - 1));
          }
        }
        k = end + 1;
        continue;
      }
      ++k;
    }
    if (!closed) return absl::OkStatus();
    const int depth = static_cast<int>(open.size()) + 1;
    if (depth > kMaxUrdfDepth) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ":", element.line, ": <", element.name.substr(0, 40), "> is nested ",
                       depth, " elements deep, more than the ", kMaxUrdfDepth, " a URDF may have"));
    }
    const int index = static_cast<int>(scan->elements.size());
    if (element.parent >= 0) scan->elements[element.parent].children.push_back(index);
    scan->elements.push_back(std::move(element));
    if (!self_closing) open.push_back(index);
    advance_to(k + 1);
  }
  scan->complete = open.empty() && !scan->elements.empty();
  return absl::OkStatus();
}

// Checks the <collision> elements of each <link> in the text against what urdfdom read:
// one it dropped is an error naming the link (an unknown or empty <geometry> by its name).
absl::Status CheckCollisionsRead(const XmlScan& scan, const urdf::ModelInterface& model,
                                 const std::string& where, const std::string& urdfdom_errors) {
  if (!scan.complete) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, " could not be scanned for its <collision> elements"));
  }
  const XmlElement& robot = scan.elements.front();
  for (int link_index : robot.children) {
    const XmlElement& link = scan.elements[static_cast<std::size_t>(link_index)];
    if (link.name != "link") continue;
    int collisions = 0;
    for (int child : link.children) {
      const XmlElement& collision = scan.elements[static_cast<std::size_t>(child)];
      if (collision.name != "collision") continue;
      ++collisions;
      const std::string element = absl::StrCat(where, ":", collision.line, ": link '",
                                               link.name_attribute, "' <collision> #", collisions);
      const XmlElement* geometry = nullptr;
      for (int g : collision.children) {
        if (scan.elements[static_cast<std::size_t>(g)].name == "geometry") {
          geometry = &scan.elements[static_cast<std::size_t>(g)];
          break;
        }
      }
      if (geometry == nullptr) {
        return absl::InvalidArgumentError(absl::StrCat(element, " has no <geometry>"));
      }
      if (geometry->children.empty()) {
        return absl::InvalidArgumentError(absl::StrCat(
            element, " has an empty <geometry> (give a box, cylinder, sphere or mesh)"));
      }
      const std::string& shape =
          scan.elements[static_cast<std::size_t>(geometry->children.front())].name;
      if (shape != "box" && shape != "cylinder" && shape != "sphere" && shape != "mesh") {
        return absl::InvalidArgumentError(absl::StrCat(element, " has an unknown geometry <",
                                                       shape.substr(0, 40),
                                                       "> (known: box, cylinder, sphere, mesh)"));
      }
    }
    urdf::LinkConstSharedPtr read = model.getLink(link.name_attribute);
    if (read == nullptr) continue;  // urdfdom keeps every link it returns a model with
    std::size_t kept = read->collision_array.size();
    if (kept == 0 && read->collision != nullptr) kept = 1;
    if (kept != static_cast<std::size_t>(collisions)) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, ":", link.line, ": link '", link.name_attribute, "' has ", collisions,
          " <collision> elements but urdfdom read ", kept,
          urdfdom_errors.empty() ? "" : absl::StrCat(" (", urdfdom_errors.substr(0, 300), ")")));
    }
  }
  return absl::OkStatus();
}

// The joints must form a tree: a cycle (which would make every walk down the tree run
// forever) is an error naming a joint on it, found by a depth-first search over the
// joints' parent → child edges that does not recurse; a link that is the child of two
// joints is an error naming both.
absl::Status CheckTree(const urdf::ModelInterface& model, const std::string& where) {
  std::map<std::string, std::vector<const urdf::Joint*>> children;  // by parent link
  std::map<std::string, const urdf::Joint*> parent_of;              // by child link
  for (const auto& [name, joint] : model.joints_) {
    if (joint == nullptr) continue;
    children[joint->parent_link_name].push_back(joint.get());
  }
  enum Color { kWhite, kGray, kBlack };
  std::map<std::string, Color> color;
  for (const auto& [name, link] : model.links_) color[name] = kWhite;
  for (const auto& [start, unused] : model.links_) {
    if (color[start] != kWhite) continue;
    // Each frame: a link and the next of its child joints to follow.
    std::vector<std::pair<std::string, std::size_t>> stack = {{start, 0}};
    color[start] = kGray;
    while (!stack.empty()) {
      auto& [link, next] = stack.back();
      const auto found = children.find(link);
      if (found == children.end() || next >= found->second.size()) {
        color[link] = kBlack;
        stack.pop_back();
        continue;
      }
      const urdf::Joint* joint = found->second[next++];
      const std::string& child = joint->child_link_name;
      const Color c = color.count(child) != 0 ? color[child] : kBlack;  // unknown: urdfdom's
      if (c == kGray) {
        // A back edge: `joint` closes a cycle through the links on the stack from `child`.
        std::vector<std::string> cycle;
        bool on = false;
        for (const auto& [l, unused_next] : stack) {
          on = on || l == child;
          if (on) cycle.push_back(l);
        }
        cycle.push_back(child);
        return absl::InvalidArgumentError(absl::StrCat(
            where, ": joint '", joint->name, "' closes a cycle of links (",
            absl::StrJoin(cycle.size() > 8
                              ? std::vector<std::string>(cycle.begin(), cycle.begin() + 8)
                              : cycle,
                          " -> "),
            cycle.size() > 8 ? " -> ..." : "", "); the joints of a URDF must form a tree"));
      }
      if (c == kWhite) {
        color[child] = kGray;
        stack.push_back({child, 0});
      }
    }
  }
  for (const auto& [name, joint] : model.joints_) {
    if (joint == nullptr) continue;
    auto [it, inserted] = parent_of.emplace(joint->child_link_name, joint.get());
    if (!inserted) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, ": link '", joint->child_link_name, "' is the child of two joints, '",
          it->second->name, "' and '", joint->name, "'; the joints of a URDF must form a tree"));
    }
  }
  return absl::OkStatus();
}

// Drops the links' child pointers, which urdfdom holds as shared_ptr: in a URDF with a cycle
// they hold each other, and the model would never be freed.
void BreakLinkCycles(const urdf::ModelInterface& model) {
  std::vector<urdf::LinkSharedPtr> links;
  model.getLinks(links);
  for (const urdf::LinkSharedPtr& link : links) link->child_links.clear();
}

}  // namespace

// Turns a parsed urdfdom model into a RobotModel (a friend, so it can fill the members).
struct RobotModelBuilder {
  static absl::StatusOr<RobotModel> Build(const urdf::ModelInterface& model,
                                          const std::string& source,
                                          const RobotModelOptions& options);
};

absl::StatusOr<RobotModel> RobotModelBuilder::Build(const urdf::ModelInterface& model,
                                                    const std::string& source,
                                                    const RobotModelOptions& options) {
  const std::string where = absl::StrCat("URDF '", source, "'");
  if (absl::Status s = CheckInputRange(options.default_acceleration, kJointAccelerationRange,
                                       kUnitRadPerS2, "options.default_acceleration");
      !s.ok()) {
    return s;
  }
  if (absl::Status s = CheckInputRange(options.default_jerk, kJointJerkRange, kUnitRadPerS3,
                                       "options.default_jerk");
      !s.ok()) {
    return s;
  }
  // Before anything walks the tree: it must be one (a cycle makes every walk endless).
  if (absl::Status s = CheckTree(model, where); !s.ok()) return s;
  for (const auto& [name, joint] : model.joints_) {
    if (joint == nullptr) continue;
    if (std::string v = PoseViolation(joint->parent_to_joint_origin_transform,
                                      absl::StrCat(where, ": joint '", joint->name, "'"));
        !v.empty()) {
      return absl::InvalidArgumentError(v);
    }
  }
  urdf::LinkConstSharedPtr root = model.getRoot();
  if (root == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(where, " has no root link"));
  }
  const std::string base_name = options.base_link.empty() ? root->name : options.base_link;
  urdf::LinkConstSharedPtr base = model.getLink(base_name);
  if (base == nullptr) {
    return absl::NotFoundError(
        absl::StrCat(where, " has no link named '", base_name, "' (base_link)"));
  }

  // Non-fixed joints (revolute, continuous, prismatic, ...) from `base` down to `link`.
  const auto parent_joint = [](const urdf::Link& link) -> const urdf::Joint* {
    return link.parent_joint.get();
  };

  std::string flange_name = options.flange_link;
  if (flange_name.empty()) {
    // The leaves below the base with the most movable joints on their path.
    std::vector<std::string> candidates;
    int best = -1;
    // Searched below the top of the base's fixed-joint ancestors, so that a base on a side
    // branch finds the flange beside it.
    urdf::LinkConstSharedPtr top = base;
    while (top->getParent() != nullptr && parent_joint(*top) != nullptr &&
           parent_joint(*top)->type == urdf::Joint::FIXED) {
      top = top->getParent();
    }
    std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack = {{top, 0}};
    while (!stack.empty()) {
      auto [link, movable] = stack.back();
      stack.pop_back();
      if (link->child_links.empty()) {
        if (movable > best) {
          best = movable;
          candidates.clear();
        }
        if (movable == best) candidates.push_back(link->name);
        continue;
      }
      for (const urdf::LinkSharedPtr& child : link->child_links) {
        const urdf::Joint* joint = parent_joint(*child);
        const bool moves = joint != nullptr && (IsRevolute(*joint) || IsOtherMovable(*joint));
        stack.push_back({child, movable + (moves ? 1 : 0)});
      }
    }
    if (candidates.size() == 1) {
      flange_name = candidates.front();
    } else {
      for (const char* preferred : {"tool0", "flange"}) {
        for (const std::string& candidate : candidates) {
          if (candidate == preferred) flange_name = candidate;
        }
        if (!flange_name.empty()) break;
      }
      if (flange_name.empty()) {
        std::sort(candidates.begin(), candidates.end());
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": the flange link is ambiguous, candidates are ",
                         absl::StrJoin(candidates, ", "), "; set flange_link"));
      }
    }
  }
  urdf::LinkConstSharedPtr flange = model.getLink(flange_name);
  if (flange == nullptr) {
    return absl::NotFoundError(
        absl::StrCat(where, " has no link named '", flange_name, "' (flange_link)"));
  }

  // The way from the base to the flange: up from the base through fixed joints to the
  // lowest link that is an ancestor of the flange (the base itself when the flange is below
  // it), then down through the chain.
  std::set<std::string> above_flange;  // the flange and its ancestors
  for (urdf::LinkConstSharedPtr link = flange; link != nullptr; link = link->getParent()) {
    above_flange.insert(link->name);
  }
  Isometry3 X_TB = Isometry3::Identity();  // the base in the turning link T (below)
  urdf::LinkConstSharedPtr turn = base;
  while (above_flange.count(turn->name) == 0) {
    const urdf::Joint* joint = parent_joint(*turn);
    urdf::LinkConstSharedPtr parent = turn->getParent();
    if (joint == nullptr || parent == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": flange link '", flange_name,
                                                     "' is not connected to base link '", base_name,
                                                     "'"));
    }
    if (joint->type != urdf::Joint::FIXED) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, ": base link '", base_name, "' reaches flange link '", flange_name,
          "' only through ", TypeName(*joint), " joint '", joint->name, "' above the base; the ",
          "flange must be reached from the base by going up through fixed joints only, then ",
          "down through the chain's joints"));
    }
    X_TB = ToIsometry(joint->parent_to_joint_origin_transform) * X_TB;
    turn = parent;
  }
  std::vector<const urdf::Joint*> chain;
  {
    urdf::LinkConstSharedPtr link = flange;
    while (link->name != turn->name) {
      const urdf::Joint* joint = parent_joint(*link);
      chain.push_back(joint);
      link = link->getParent();
    }
    std::reverse(chain.begin(), chain.end());
  }

  std::vector<std::string> revolute_names;
  for (const urdf::Joint* joint : chain) {
    if (IsMimic(*joint) && joint->type != urdf::Joint::FIXED) {
      return absl::UnimplementedError(absl::StrCat(
          where, ": joint '", joint->name, "' between '", base_name, "' and '", flange_name,
          "' is a mimic of '", joint->mimic->joint_name,
          "'; mimic joints inside the base-to-flange chain are not supported (the chain's ",
          "kinematics and IK assume 6 independent joints)"));
    }
    if (IsOtherMovable(*joint)) {
      return absl::UnimplementedError(absl::StrCat(
          where, ": joint '", joint->name, "' between '", base_name, "' and '", flange_name,
          "' is ", TypeName(*joint), "; only revolute and continuous joints are supported"));
    }
    if (joint->type == urdf::Joint::UNKNOWN) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": joint '", joint->name, "' has an unknown type"));
    }
    if (IsRevolute(*joint)) revolute_names.push_back(joint->name);
  }
  if (revolute_names.size() != static_cast<size_t>(kDof)) {
    return absl::UnimplementedError(
        absl::StrCat(where, ": the chain from '", base_name, "' to '", flange_name, "' has ",
                     revolute_names.size(), " revolute joints (",
                     absl::StrJoin(revolute_names, ", "), "); exactly 6 are required"));
  }

  // Position limits of a revolute joint (chain or mimic) into *lower, *upper.
  const auto position_limits = [&](const urdf::Joint& joint, double* lower,
                                   double* upper) -> absl::Status {
    // urdfdom refuses a revolute joint without <limit>.
    *lower = joint.limits ? joint.limits->lower : 0.0;
    *upper = joint.limits ? joint.limits->upper : 0.0;
    if (!(*lower < *upper) || !std::isfinite(*lower) || !std::isfinite(*upper)) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": joint '", joint.name, "' has lower limit ", *lower,
                       " rad not below upper limit ", *upper, " rad"));
    }
    for (const auto& [value, what] : {std::pair{*lower, "lower"}, std::pair{*upper, "upper"}}) {
      if (std::string v = RangeViolation(value, kJointPositionLimitRange, kUnitRad); !v.empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": joint '", joint.name, "' <limit ", what, "> ", v));
      }
    }
    return absl::OkStatus();
  };
  const auto normalized_axis = [&](const urdf::Joint& joint, Vector3* out) -> absl::Status {
    const Vector3 axis(joint.axis.x, joint.axis.y, joint.axis.z);
    const double norm = axis.norm();
    if (!(norm > 1e-12) || !std::isfinite(norm)) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": joint '", joint.name, "' has a zero rotation axis"));
    }
    *out = axis / norm;
    return absl::OkStatus();
  };

  RobotModel robot;
  robot.name_ = model.getName();
  robot.base_link_ = base_name;
  robot.flange_link_ = flange_name;
  // The chain starts at the turning link T, which is fixed to the base: X_BT first.
  Isometry3 X_accumulated = X_TB.inverse(Eigen::Isometry);
  int index = 0;
  std::map<std::string, int> chain_index_of_joint;
  for (const urdf::Joint* joint : chain) {
    X_accumulated = X_accumulated * ToIsometry(joint->parent_to_joint_origin_transform);
    if (IsRevolute(*joint)) {
      ChainJoint& out = robot.joints_[index];
      out.name = joint->name;
      out.child_link = joint->child_link_name;
      out.X_PJ = X_accumulated;
      X_accumulated = Isometry3::Identity();
      if (absl::Status s = normalized_axis(*joint, &out.axis); !s.ok()) return s;
      JointLimits& limits = out.limits;
      if (joint->type == urdf::Joint::CONTINUOUS) {
        limits.lower = -kContinuousLimit;
        limits.upper = kContinuousLimit;
      } else if (absl::Status s = position_limits(*joint, &limits.lower, &limits.upper); !s.ok()) {
        return s;
      }
      const double velocity = joint->limits ? joint->limits->velocity : 0.0;
      if (!(velocity > 0) || !std::isfinite(velocity)) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, ": joint '", joint->name,
            "' needs a velocity limit > 0 rad/s (<limit velocity=...>), got ", velocity));
      }
      if (std::string v = RangeViolation(velocity, kJointVelocityRange, kUnitRadPerS); !v.empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": joint '", joint->name, "' <limit velocity> ", v));
      }
      limits.velocity = velocity;
      limits.acceleration = options.default_acceleration;
      limits.jerk = options.default_jerk;
      chain_index_of_joint[joint->name] = index;
      ++index;
    }
  }
  robot.X_6F_ = X_accumulated;
  robot.Precompute();

  // The links that carry the base (the base and its ancestors): a mimic joint may not move
  // them.
  std::set<std::string> carries_base;
  for (urdf::LinkConstSharedPtr link = base; link != nullptr; link = link->getParent()) {
    carries_base.insert(link->name);
  }
  // A mimic joint's master, resolved to a chain joint through chains of mimics, with the
  // multiplier and offset composed. Returns the chain index via *master.
  const auto resolve_mimic = [&](const urdf::Joint& joint, int* master, double* multiplier,
                                 double* offset) -> absl::Status {
    *multiplier = 1;
    *offset = 0;
    const urdf::Joint* current = &joint;
    std::set<std::string> seen;
    while (true) {
      const urdf::JointMimic& mimic = *current->mimic;
      if (!std::isfinite(mimic.multiplier) || std::abs(mimic.multiplier) > kMaxMimicMultiplier) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, ": joint '", current->name, "' <mimic multiplier> must be within [-",
            kMaxMimicMultiplier, ", ", kMaxMimicMultiplier, "], got ", mimic.multiplier));
      }
      if (std::string v = RangeViolation(mimic.offset, kJointPositionLimitRange, kUnitRad);
          !v.empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": joint '", current->name, "' <mimic offset> ", v));
      }
      // q_current = m·q_next + o, and what came before is multiplier·q_current + offset.
      *offset += *multiplier * mimic.offset;
      *multiplier *= mimic.multiplier;
      seen.insert(current->name);
      const auto chain_found = chain_index_of_joint.find(mimic.joint_name);
      if (chain_found != chain_index_of_joint.end()) {
        *master = chain_found->second;
        return absl::OkStatus();
      }
      urdf::JointConstSharedPtr next = model.getJoint(mimic.joint_name);
      if (next == nullptr) {
        return absl::InvalidArgumentError(absl::StrCat(where, ": mimic joint '", current->name,
                                                       "' mimics joint '", mimic.joint_name,
                                                       "', which the URDF does not have"));
      }
      if (seen.count(next->name) != 0) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, ": mimic joints '", current->name, "' and '", next->name,
            "' mimic each other in a cycle; a mimic joint must end at one of the 6 chain joints"));
      }
      if (!IsMimic(*next) || next->type == urdf::Joint::FIXED) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": mimic joint '", current->name, "' mimics joint '", next->name,
                         "', which is neither one of the 6 chain joints (",
                         absl::StrJoin(revolute_names, ", "), ") nor a mimic of one"));
      }
      current = next.get();
    }
  };

  // Every link's pose with all joints at 0, in the root; the moving frame each link rides on
  // and that frame's pose at 0 in the root.
  std::map<std::string, Isometry3> X_root_link;
  std::map<std::string, int> frame_of_link;
  std::vector<Isometry3> X_root_frame;          // [0]: base, [f + 1]: moving frame f
  std::vector<urdf::LinkConstSharedPtr> order;  // depth-first from the root
  {
    std::vector<urdf::LinkConstSharedPtr> stack = {root};
    X_root_link[root->name] = Isometry3::Identity();
    while (!stack.empty()) {
      urdf::LinkConstSharedPtr link = stack.back();
      stack.pop_back();
      order.push_back(link);
      for (auto it = link->child_links.rbegin(); it != link->child_links.rend(); ++it) {
        const urdf::Joint* joint = parent_joint(**it);
        const Isometry3 X_PC =
            joint ? ToIsometry(joint->parent_to_joint_origin_transform) : Isometry3::Identity();
        X_root_link[(*it)->name] = X_root_link[link->name] * X_PC;
        stack.push_back(*it);
      }
    }
  }
  X_root_frame.push_back(X_root_link[base_name]);
  for (int i = 0; i < kDof; ++i) {
    X_root_frame.push_back(X_root_frame[i] * robot.joints_[i].X_PJ);
  }
  for (const urdf::LinkConstSharedPtr& link : order) {
    const urdf::Joint* joint = parent_joint(*link);
    urdf::LinkConstSharedPtr parent = link->getParent();
    int frame = -1;
    if (joint == nullptr || parent == nullptr) {
      frame = -1;  // the root
    } else if (const auto found = chain_index_of_joint.find(joint->name);
               found != chain_index_of_joint.end()) {
      frame = found->second;
    } else if (IsMimic(*joint) && joint->type != urdf::Joint::FIXED) {
      if (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::CONTINUOUS) {
        return absl::UnimplementedError(absl::StrCat(
            where, ": mimic joint '", joint->name, "' is ", TypeName(*joint),
            "; only revolute and continuous mimic joints are supported (make it fixed to keep ",
            "its link at the joint's zero position)"));
      }
      if (carries_base.count(link->name) != 0) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": mimic joint '", joint->name, "' carries base link '", base_name,
                         "'; a mimic joint must be off the way from the base to the flange"));
      }
      MimicJoint mimic;
      mimic.name = joint->name;
      mimic.child_link = link->name;
      if (absl::Status s = resolve_mimic(*joint, &mimic.master, &mimic.multiplier, &mimic.offset);
          !s.ok()) {
        return s;
      }
      mimic.master_name = robot.joints_[mimic.master].name;
      mimic.parent_frame = frame_of_link.at(parent->name);
      if (absl::Status s = normalized_axis(*joint, &mimic.axis); !s.ok()) return s;
      mimic.has_position_limits = joint->type == urdf::Joint::REVOLUTE;
      if (mimic.has_position_limits) {
        if (absl::Status s = position_limits(*joint, &mimic.lower, &mimic.upper); !s.ok()) {
          return s;
        }
      }
      // The joint frame at angle 0, in the root and in its parent frame.
      const Isometry3& X_root_parent = X_root_frame[static_cast<size_t>(mimic.parent_frame + 1)];
      mimic.X_PJ = X_root_parent.inverse(Eigen::Isometry) * X_root_link[link->name];
      frame = kDof + static_cast<int>(robot.mimic_joints_.size());
      X_root_frame.push_back(X_root_link[link->name]);
      robot.mimic_joints_.push_back(std::move(mimic));
    } else {
      frame = frame_of_link.at(parent->name);
    }
    frame_of_link[link->name] = frame;
  }
  // The turning link, the base and the links between are above every chain joint and below
  // no mimic joint (refused above): all of them ride on the base (frame −1).
  for (const urdf::LinkConstSharedPtr& link : order) {
    const int frame = frame_of_link.at(link->name);
    LinkAttachment attachment;
    attachment.name = link->name;
    attachment.frame = frame;
    attachment.X_FL = X_root_frame[static_cast<size_t>(frame + 1)].inverse(Eigen::Isometry) *
                      X_root_link[link->name];
    if (absl::Status status = CollectCollisions(*link, where, &attachment.collisions);
        !status.ok()) {
      return status;
    }
    robot.links_.push_back(std::move(attachment));
  }
  return robot;
}

absl::StatusOr<RobotModel> RobotModel::FromUrdfString(const std::string& xml,
                                                      const std::string& source,
                                                      const RobotModelOptions& options) {
  const std::string where = absl::StrCat("URDF '", source, "'");
  if (xml.size() > kMaxUrdfBytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        where, " is ", xml.size(), " bytes, more than the limit of ", kMaxUrdfBytes, " bytes"));
  }
  // Before TinyXML sees the text: its nesting (TinyXML recurses per level) and size.
  XmlScan scan;
  if (absl::Status s = ScanXml(xml, where, &scan); !s.ok()) return s;
  std::size_t links = 0, joints = 0;
  if (!scan.elements.empty()) {
    for (int child : scan.elements.front().children) {
      const std::string& name = scan.elements[static_cast<std::size_t>(child)].name;
      links += name == "link" ? 1 : 0;
      joints += name == "joint" ? 1 : 0;
    }
  }
  if (links > kMaxUrdfLinks || joints > kMaxUrdfLinks) {
    return absl::ResourceExhaustedError(absl::StrCat(where, " has ", links, " links and ", joints,
                                                     " joints, more than the limit of ",
                                                     kMaxUrdfLinks, " each"));
  }
  try {
    urdf::ModelInterfaceSharedPtr model;
    std::string errors;
    {
      std::lock_guard<std::mutex> lock(ParseMutex());
      CapturingOutputHandler handler;
      console_bridge::useOutputHandler(&handler);
      try {
        model = urdf::parseURDF(xml);
      } catch (...) {
        console_bridge::restorePreviousOutputHandler();
        throw;
      }
      console_bridge::restorePreviousOutputHandler();
      errors = handler.errors();
    }
    if (model == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat(
          "URDF '", source, "' could not be parsed: ", errors.empty() ? "malformed XML" : errors));
    }
    const absl::Status read = CheckCollisionsRead(scan, *model, where, errors);
    absl::StatusOr<RobotModel> robot =
        read.ok() ? RobotModelBuilder::Build(*model, source, options) : read;
    BreakLinkCycles(*model);
    return robot;
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("URDF '", source, "' could not be parsed: ", e.what()));
  } catch (...) {
    return absl::InternalError(absl::StrCat("URDF '", source, "': unexpected exception"));
  }
}

absl::StatusOr<RobotModel> RobotModel::FromUrdfFile(const std::string& path,
                                                    const RobotModelOptions& options) {
  try {
    std::ifstream file(path, std::ios::binary);
    if (!file) return absl::NotFoundError(absl::StrCat("URDF file '", path, "' cannot be read"));
    // At most one byte past the limit is read, whatever the file's size (FromUrdfString
    // refuses it then).
    std::string text;
    std::array<char, 1 << 16> buffer;
    while (file && text.size() <= kMaxUrdfBytes) {
      file.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      text.append(buffer.data(), static_cast<std::size_t>(file.gcount()));
    }
    return FromUrdfString(text, path, options);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("URDF file '", path, "': ", e.what()));
  }
}

void RobotModel::Precompute() {
  Matrix3 previous = Matrix3::Identity();  // align_ of the previous frame
  for (int i = 0; i < kDof; ++i) {
    align_[i] = AlignZTo(joints_[i].axis);
    step_[i].R = previous.transpose() * joints_[i].X_PJ.linear() * align_[i];
    step_[i].p = previous.transpose() * joints_[i].X_PJ.translation();
    previous = align_[i];
  }
  flange_step_.R = previous.transpose() * X_6F_.linear();
  flange_step_.p = previous.transpose() * X_6F_.translation();
}

void RobotModel::SetPositionLimits(int index, double lower, double upper) {
  assert(index >= 0 && index < kDof && std::isfinite(lower) && std::isfinite(upper) &&
         lower < upper);
  if (index < 0 || index >= kDof || !std::isfinite(lower) || !std::isfinite(upper) ||
      !(lower < upper)) {
    return;
  }
  joints_[index].limits.lower = lower;
  joints_[index].limits.upper = upper;
}

void RobotModel::SetDynamicLimits(int index, double acceleration, double jerk) {
  assert(index >= 0 && index < kDof && acceleration > 0 && jerk > 0);
  if (index < 0 || index >= kDof || !(acceleration > 0) || !(jerk > 0)) return;
  joints_[index].limits.acceleration = acceleration;
  joints_[index].limits.jerk = jerk;
}

namespace {

// M ← M·Rz(angle) given cos and sin: mixes the first two columns.
inline void RotateColumnsZ(double c, double s, Matrix3* M) {
  for (int r = 0; r < 3; ++r) {
    const double m0 = (*M)(r, 0);
    const double m1 = (*M)(r, 1);
    (*M)(r, 0) = c * m0 + s * m1;
    (*M)(r, 1) = c * m1 - s * m0;
  }
}

}  // namespace

void RobotModel::InternalFrames(const Joints& q, std::array<Matrix3, kDof>* R,
                                std::array<Vector3, kDof>* p) const {
  Matrix3 R_current = step_[0].R;
  Vector3 p_current = step_[0].p;
  RotateColumnsZ(std::cos(q[0]), std::sin(q[0]), &R_current);
  (*R)[0] = R_current;
  (*p)[0] = p_current;
  for (int i = 1; i < kDof; ++i) {
    p_current.noalias() += R_current * step_[i].p;
    const Matrix3 R_next = R_current * step_[i].R;
    R_current = R_next;
    RotateColumnsZ(std::cos(q[i]), std::sin(q[i]), &R_current);
    (*R)[i] = R_current;
    (*p)[i] = p_current;
  }
}

Isometry3 RobotModel::ForwardKinematics(const Joints& q) const {
  Matrix3 R = step_[0].R;
  Vector3 p = step_[0].p;
  RotateColumnsZ(std::cos(q[0]), std::sin(q[0]), &R);
  for (int i = 1; i < kDof; ++i) {
    p.noalias() += R * step_[i].p;
    const Matrix3 R_next = R * step_[i].R;
    R = R_next;
    RotateColumnsZ(std::cos(q[i]), std::sin(q[i]), &R);
  }
  Isometry3 X;
  X.matrix().row(3) << 0, 0, 0, 1;
  X.translation() = p + R * flange_step_.p;
  X.linear() = R * flange_step_.R;
  return X;
}

void RobotModel::JointFrames(const Joints& q, std::array<Isometry3, kDof>* X_B) const {
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  InternalFrames(q, &R, &p);
  for (int i = 0; i < kDof; ++i) {
    Isometry3& X = (*X_B)[i];
    X.matrix().row(3) << 0, 0, 0, 1;
    X.linear() = R[i] * align_[i].transpose();
    X.translation() = p[i];
  }
}

void RobotModel::Kinematics(const Joints& q, const Joints& v, const Isometry3& X_FT,
                            Isometry3* X_BT, Jacobian* J, Twist* J_dot_v) const {
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  InternalFrames(q, &R, &p);
  const Matrix3 R_BF = R[kDof - 1] * flange_step_.R;
  const Vector3 p_BF = p[kDof - 1] + R[kDof - 1] * flange_step_.p;
  const Vector3 p_BT = p_BF + R_BF * X_FT.translation();
  X_BT->matrix().row(3) << 0, 0, 0, 1;
  X_BT->linear() = R_BF * X_FT.linear();
  X_BT->translation() = p_BT;

  // For joint i with unit axis z_i through p_i: J_i = [z_i × (p_T − p_i); z_i]. Its time
  // derivative uses ż_i = ω_{i−1} × z_i (ω_{i−1} = Σ_{k<i} z_k v_k, the angular velocity of
  // the frame carrying axis i) and d/dt (p_T − p_i) = v_T − v_i, where v_i, the velocity of
  // the point p_i fixed in frame i−1, follows v_i = v_{i−1} + ω_{i−1} × (p_i − p_{i−1}).
  std::array<Vector3, kDof> z_dot, v_point;
  Vector3 omega = Vector3::Zero();
  Vector3 velocity = Vector3::Zero();
  for (int i = 0; i < kDof; ++i) {
    const Vector3 z = R[i].col(2);
    if (i > 0) velocity += omega.cross(p[i] - p[i - 1]);
    v_point[i] = velocity;
    z_dot[i] = omega.cross(z);
    omega += z * v[i];
    J->col(i).head<3>() = z.cross(p_BT - p[i]);
    J->col(i).tail<3>() = z;
  }
  const Vector3 v_T = velocity + omega.cross(p_BT - p[kDof - 1]);
  Vector3 linear = Vector3::Zero();
  Vector3 angular = Vector3::Zero();
  for (int i = 0; i < kDof; ++i) {
    const Vector3 z = R[i].col(2);
    linear += v[i] * (z_dot[i].cross(p_BT - p[i]) + z.cross(v_T - v_point[i]));
    angular += v[i] * z_dot[i];
  }
  J_dot_v->head<3>() = linear;
  J_dot_v->tail<3>() = angular;
}

Jacobian RobotModel::TcpJacobian(const Joints& q, const Isometry3& X_FT) const {
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  InternalFrames(q, &R, &p);
  const Matrix3 R_BF = R[kDof - 1] * flange_step_.R;
  const Vector3 p_BT = p[kDof - 1] + R[kDof - 1] * flange_step_.p + R_BF * X_FT.translation();
  Jacobian J;
  for (int i = 0; i < kDof; ++i) {
    const Vector3 z = R[i].col(2);
    J.col(i).head<3>() = z.cross(p_BT - p[i]);
    J.col(i).tail<3>() = z;
  }
  return J;
}

void RobotModel::LinkFrames(const Joints& q, std::span<Isometry3> X_B) const {
  assert(X_B.size() >= static_cast<size_t>(frame_count()));
  std::array<Matrix3, kDof> R;
  std::array<Vector3, kDof> p;
  InternalFrames(q, &R, &p);
  const size_t chain = std::min<size_t>(kDof, X_B.size());
  for (size_t i = 0; i < chain; ++i) {
    Isometry3& X = X_B[i];
    X.matrix().row(3) << 0, 0, 0, 1;
    X.linear() = R[i] * align_[i].transpose();
    X.translation() = p[i];
  }
  const size_t frames = std::min<size_t>(static_cast<size_t>(frame_count()), X_B.size());
  for (size_t f = kDof; f < frames; ++f) {
    const MimicJoint& m = mimic_joints_[f - kDof];
    const Eigen::AngleAxisd turn(m.multiplier * q[m.master] + m.offset, m.axis);
    Isometry3& X = X_B[f];
    X.matrix().row(3) << 0, 0, 0, 1;
    if (m.parent_frame < 0) {
      X.linear() = m.X_PJ.linear() * turn.toRotationMatrix();
      X.translation() = m.X_PJ.translation();
    } else {
      const Isometry3& X_BP = X_B[static_cast<size_t>(m.parent_frame)];
      X.linear() = X_BP.linear() * (m.X_PJ.linear() * turn.toRotationMatrix());
      X.translation() = X_BP.translation() + X_BP.linear() * m.X_PJ.translation();
    }
  }
}

int RobotModel::ParentFrame(int frame) const {
  assert(frame >= 0 && frame < frame_count());
  if (frame < kDof) return frame - 1;
  return mimic_joints_[static_cast<size_t>(frame - kDof)].parent_frame;
}

const std::string& RobotModel::FrameJointName(int frame) const {
  assert(frame >= 0 && frame < frame_count());
  if (frame < kDof) return joints_[static_cast<size_t>(frame)].name;
  return mimic_joints_[static_cast<size_t>(frame - kDof)].name;
}

int RobotModel::MimicOutsideLimits(const Joints& q, double margin) const {
  for (size_t k = 0; k < mimic_joints_.size(); ++k) {
    const MimicJoint& m = mimic_joints_[k];
    if (!m.has_position_limits) continue;
    const double angle = m.multiplier * q[m.master] + m.offset;
    if (!(angle >= m.lower - margin && angle <= m.upper + margin)) return static_cast<int>(k);
  }
  return -1;
}

bool RobotModel::WithinLimits(const Joints& q, double margin) const {
  for (int i = 0; i < kDof; ++i) {
    const JointLimits& limits = joints_[i].limits;
    if (!(q[i] >= limits.lower - margin && q[i] <= limits.upper + margin)) return false;
  }
  return MimicOutsideLimits(q, margin) < 0;
}

}  // namespace cellpath::core
