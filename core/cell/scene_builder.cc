// BuildScene: the collision scene of a loaded cell (declared in cell.h).

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <system_error>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/cell/cell.h"
#include "core/cell/cell_internal.h"
#include "core/common/interrupt.h"
#include "core/scene/mesh.h"
#include "core/scene/mesh_sandbox.h"

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;

std::string Quote(const std::string& value) {
  constexpr std::size_t kMaxQuoted = 80;
  std::string quoted = absl::CHexEscape(value.substr(0, kMaxQuoted));
  if (value.size() > kMaxQuoted) quoted += "...";
  return absl::StrCat("'", quoted, "'");
}

// The name of body `index` of a link with `count` collision elements.
std::string LinkBodyName(const LinkAttachment& link, std::size_t index) {
  return link.collisions.size() == 1 ? link.name : absl::StrCat(link.name, "/", index);
}

std::string ToolBodyName(const ToolPart& part) { return "tool/" + part.name; }
std::string FixtureBodyName(const Fixture& fixture) { return "fixture/" + fixture.name; }
constexpr char kWorkpieceBody[] = "workpiece";
constexpr char kEnvironmentBody[] = "environment";

// Prefixes a status with the cell and the body, keeping its code.
absl::Status BodyError(const Cell& cell, const std::string& body, const absl::Status& status) {
  return absl::Status(status.code(), absl::StrCat("cell ", Quote(cell.name), ": body ", Quote(body),
                                                  ": ", status.message()));
}

// Reads a cell's mesh files as CellLoadOptions say: in one sandbox session (one worker for
// all of them), under the interrupt, each reported in files_read before it is read.
class MeshReader {
 public:
  explicit MeshReader(const CellLoadOptions& options) : options_(options) {
    if (options.sandbox != nullptr) session_.emplace(*options.sandbox);
  }

  // Loads a mesh file named `uri` in the cell (package://, relative or absolute).
  absl::StatusOr<TriangleMesh> Load(const Cell& cell, const std::string& body,
                                    const std::string& uri, MeshLoadOptions mesh_options) {
    if (options_.interrupt != nullptr) {
      if (absl::Status s = options_.interrupt->Check("cell load"); !s.ok()) {
        return absl::Status(s.code(), absl::StrCat("cell ", Quote(cell.name), ": ", s.message()));
      }
    }
    absl::StatusOr<std::string> path = ResolveUri(cell, uri);
    if (!path.ok()) {
      return BodyError(cell, body,
                       absl::Status(path.status().code(), absl::StrCat("mesh ", Quote(uri), ": ",
                                                                       path.status().message())));
    }
    if (std::vector<std::string>* files = options_.files_read; files != nullptr) {
      if (std::find(files->begin(), files->end(), *path) == files->end()) files->push_back(*path);
    }
    std::error_code error;
    if (!fs::is_regular_file(*path, error)) {
      return BodyError(cell, body,
                       absl::NotFoundError(absl::StrCat("mesh file not found: ", Quote(uri))));
    }
    mesh_options.interrupt = options_.interrupt;
    absl::StatusOr<TriangleMesh> mesh =
        session_ ? session_->LoadMesh(*path, mesh_options) : LoadMesh(*path, mesh_options);
    if (!mesh.ok()) return BodyError(cell, body, mesh.status());
    return mesh;
  }

 private:
  const CellLoadOptions& options_;
  std::optional<MeshSandbox::Session> session_;
};

absl::StatusOr<TriangleMesh> LinkMesh(MeshReader& reader, const Cell& cell, const std::string& body,
                                      const CollisionGeometry& geometry) {
  switch (geometry.type) {
    case CollisionGeometry::Type::kMesh: {
      // URDF meshes are in metres (COLLADA files keep their own <unit>), scaled by <mesh scale>.
      MeshLoadOptions options;
      options.unit = 1.0;
      options.scale = geometry.scale;
      return reader.Load(cell, body, geometry.filename, options);
    }
    case CollisionGeometry::Type::kBox:
      return MakeBox(geometry.size);
    case CollisionGeometry::Type::kCylinder:
      return MakeCylinder(geometry.radius, geometry.length);
    case CollisionGeometry::Type::kSphere:
      return MakeSphere(geometry.radius);
  }
  return BodyError(cell, body, absl::InternalError("unknown collision geometry type"));
}

MeshLoadOptions FileOptions(double length_unit, bool length_unit_given) {
  MeshLoadOptions options;
  options.unit = length_unit;
  options.override_collada_unit = length_unit_given;
  return options;
}

}  // namespace

std::vector<std::string> SceneBodyNames(const Cell& cell) {
  std::vector<std::string> names;
  for (const LinkAttachment& link : cell.robot.links()) {
    for (std::size_t i = 0; i < link.collisions.size(); ++i) {
      names.push_back(LinkBodyName(link, i));
    }
  }
  for (const ToolPart& part : cell.tool.parts) names.push_back(ToolBodyName(part));
  if (!cell.workpiece.name.empty()) names.push_back(kWorkpieceBody);
  for (const Fixture& fixture : cell.fixtures) names.push_back(FixtureBodyName(fixture));
  if (!cell.environment.octomap.empty()) names.push_back(kEnvironmentBody);
  return names;
}

namespace internal {

std::map<std::string, std::vector<std::string>> BodyGroups(const Cell& cell) {
  std::map<std::string, std::vector<std::string>> groups;
  for (const std::string& name : SceneBodyNames(cell)) groups[name].push_back(name);
  for (const LinkAttachment& link : cell.robot.links()) {
    if (link.collisions.size() < 2 || groups.count(link.name) != 0) continue;
    for (std::size_t i = 0; i < link.collisions.size(); ++i) {
      groups[link.name].push_back(LinkBodyName(link, i));
    }
  }
  return groups;
}

absl::Status CheckAllowedCollisions(const Cell& cell) {
  const std::map<std::string, std::vector<std::string>> groups = BodyGroups(cell);
  for (std::size_t i = 0; i < cell.allowed_collisions.size(); ++i) {
    const AllowedCollision& pair = cell.allowed_collisions[i];
    const std::string where =
        pair.line > 0 ? absl::StrCat("cell.yaml:", pair.line, ": ") : std::string("cell.yaml: ");
    const std::string what = absl::StrCat("allowed_collisions[", i, "] [", Quote(pair.body_a), ", ",
                                          Quote(pair.body_b), "]");
    for (const std::string* body : {&pair.body_a, &pair.body_b}) {
      if (groups.count(*body) != 0) continue;
      std::vector<std::string> known;
      for (const auto& [name, unused] : groups) known.push_back(name);
      return absl::InvalidArgumentError(
          absl::StrCat(where, what, " names an unknown body ", Quote(*body),
                       " (bodies: ", known.empty() ? "none" : absl::StrJoin(known, ", "), ")"));
    }
    if (pair.body_a == pair.body_b) {
      return absl::InvalidArgumentError(absl::StrCat(where, what, " names the same body twice"));
    }
  }
  return absl::OkStatus();
}

}  // namespace internal

absl::StatusOr<SceneDescription> BuildScene(const Cell& cell) { return BuildScene(cell, {}); }

absl::StatusOr<SceneDescription> BuildScene(const Cell& cell, const CellLoadOptions& options) {
  MeshReader reader(options);
  SceneDescription scene;
  scene.X_WB = cell.X_WB;

  for (const LinkAttachment& link : cell.robot.links()) {
    for (std::size_t i = 0; i < link.collisions.size(); ++i) {
      const CollisionGeometry& geometry = link.collisions[i];
      BodyDescription body;
      body.name = LinkBodyName(link, i);
      body.kind = BodyKind::kRobotLink;
      body.frame = link.frame;  // −1 (the base) is kBaseFrame; 6.. a mimic joint's frame
      body.X_FB = link.X_FL * geometry.X_LG;
      absl::StatusOr<TriangleMesh> mesh = LinkMesh(reader, cell, body.name, geometry);
      if (!mesh.ok()) return mesh.status();
      body.mesh = *std::move(mesh);
      scene.bodies.push_back(std::move(body));
    }
  }

  for (const ToolPart& part : cell.tool.parts) {
    BodyDescription body;
    body.name = ToolBodyName(part);
    body.kind = part.role == ToolPartRole::kCutter ? BodyKind::kToolCutter : BodyKind::kToolHolder;
    body.frame = kDof - 1;  // the frame after joint 6, which carries the flange
    body.X_FB = cell.robot.X_6F() * part.X_FP;
    absl::StatusOr<TriangleMesh> mesh = reader.Load(
        cell, body.name, part.mesh, FileOptions(part.length_unit, part.length_unit_given));
    if (!mesh.ok()) return mesh.status();
    body.mesh = *std::move(mesh);
    scene.bodies.push_back(std::move(body));
  }

  if (const Workpiece& workpiece = cell.workpiece; !workpiece.name.empty()) {
    BodyDescription body;
    body.name = kWorkpieceBody;
    body.kind = BodyKind::kWorkpiece;
    body.frame = kWorldFrame;
    body.X_FB = workpiece.X_WP;
    switch (workpiece.shape) {
      case FixtureShape::kMesh: {
        absl::StatusOr<TriangleMesh> mesh =
            reader.Load(cell, body.name, workpiece.mesh,
                        FileOptions(workpiece.length_unit, workpiece.length_unit_given));
        if (!mesh.ok()) return mesh.status();
        body.mesh = *std::move(mesh);
        break;
      }
      case FixtureShape::kBox:
        body.mesh = MakeBox(workpiece.size);
        break;
      case FixtureShape::kCylinder:
        body.mesh = MakeCylinder(workpiece.radius, workpiece.length);
        break;
      case FixtureShape::kSphere:
        body.mesh = MakeSphere(workpiece.radius);
        break;
    }
    scene.bodies.push_back(std::move(body));
  }

  for (const Fixture& fixture : cell.fixtures) {
    BodyDescription body;
    body.name = FixtureBodyName(fixture);
    body.kind = BodyKind::kFixture;
    body.frame = kWorldFrame;
    body.X_FB = fixture.X_WF;
    switch (fixture.shape) {
      case FixtureShape::kMesh: {
        absl::StatusOr<TriangleMesh> mesh =
            reader.Load(cell, body.name, fixture.mesh,
                        FileOptions(fixture.length_unit, fixture.length_unit_given));
        if (!mesh.ok()) return mesh.status();
        body.mesh = *std::move(mesh);
        break;
      }
      case FixtureShape::kBox:
        body.mesh = MakeBox(fixture.size);
        break;
      case FixtureShape::kCylinder:
        body.mesh = MakeCylinder(fixture.radius, fixture.length);
        break;
      case FixtureShape::kSphere:
        body.mesh = MakeSphere(fixture.radius);
        break;
    }
    scene.bodies.push_back(std::move(body));
  }

  if (!cell.environment.octomap.empty()) {
    scene.octomap_path = cell.environment.octomap;
    scene.X_WO = cell.environment.X_WO;
  }

  if (absl::Status s = internal::CheckAllowedCollisions(cell); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("cell ", Quote(cell.name), ": ", s.message()));
  }
  const std::map<std::string, std::vector<std::string>> groups = internal::BodyGroups(cell);
  for (const AllowedCollision& pair : cell.allowed_collisions) {
    for (const std::string& a : groups.at(pair.body_a)) {
      for (const std::string& b : groups.at(pair.body_b)) {
        if (a != b) scene.allowed_pairs.emplace_back(a, b);
      }
    }
  }
  return scene;
}

}  // namespace cellpath::core
