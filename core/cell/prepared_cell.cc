#include "core/cell/prepared_cell.h"

#include <algorithm>
#include <filesystem>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"

namespace cellpath::core {
namespace {

constexpr char kWorkpieceBody[] = "workpiece";

std::vector<std::string> FilesOf(const Cell& cell) {
  std::vector<std::string> files;
  std::set<std::string> seen;
  auto add = [&](const std::string& path) {
    if (!path.empty() && seen.insert(path).second) files.push_back(path);
  };
  add((std::filesystem::path(cell.directory) / "cell.yaml").lexically_normal().string());
  add(cell.urdf);
  for (const LinkAttachment& link : cell.robot.links()) {
    for (const CollisionGeometry& geometry : link.collisions) {
      if (geometry.type != CollisionGeometry::Type::kMesh) continue;
      absl::StatusOr<std::string> path = ResolveUri(cell, geometry.filename);
      if (path.ok()) add(*path);
    }
  }
  for (const ToolPart& part : cell.tool.parts) add(part.mesh);
  add(cell.workpiece.mesh);
  for (const Fixture& fixture : cell.fixtures) {
    if (fixture.shape == FixtureShape::kMesh) add(fixture.mesh);
  }
  add(cell.environment.octomap);
  for (const CellToolpath& toolpath : cell.toolpaths) add(toolpath.file);
  return files;
}

}  // namespace

absl::StatusOr<std::unique_ptr<const PreparedCell>> PreparedCell::Load(
    const std::string& directory, const CellLoadOptions& options) {
  auto interrupted = [&]() -> absl::Status {
    if (options.interrupt == nullptr) return absl::OkStatus();
    return options.interrupt->Check("cell load");
  };
  if (absl::Status s = interrupted(); !s.ok()) return s;
  absl::StatusOr<Cell> cell = LoadCell(directory, options);
  if (!cell.ok()) return cell.status();
  if (absl::Status s = interrupted(); !s.ok()) return s;
  std::unique_ptr<PreparedCell> prepared(new PreparedCell());
  prepared->cell_ = std::move(*cell);
  // The solver and the world refer to cell_.robot, which stays where it is from here on.
  prepared->ik_ = MakeIkSolver(prepared->cell_.robot);
  absl::StatusOr<SceneDescription> scene = BuildScene(prepared->cell_, options);
  if (!scene.ok()) return scene.status();
  prepared->scene_ = std::move(*scene);
  if (absl::Status s = interrupted(); !s.ok()) return s;
  absl::StatusOr<std::unique_ptr<CollisionWorld>> world =
      CollisionWorld::Create(prepared->cell_.robot, prepared->scene_, nullptr, options.interrupt);
  if (!world.ok()) {
    return absl::Status(world.status().code(),
                        absl::StrCat(prepared->cell_.name, ": ", world.status().message()));
  }
  prepared->world_ = std::move(*world);
  prepared->files_ = FilesOf(prepared->cell_);
  if (options.files_read != nullptr) {
    for (const std::string& file : prepared->files_) {
      std::vector<std::string>& read = *options.files_read;
      if (std::find(read.begin(), read.end(), file) == read.end()) read.push_back(file);
    }
  }
  return std::unique_ptr<const PreparedCell>(std::move(prepared));
}

PlanContext PreparedCell::context() const {
  PlanContext context;
  context.robot = &cell_.robot;
  context.ik = ik_.get();
  context.X_FT = cell_.tool.X_FT;
  return context;
}

ValidationOptions PreparedCell::validation_options() const {
  return ToValidationOptions(cell_.validation);
}

absl::StatusOr<Isometry3> PreparedCell::WorkpieceInBase(
    const std::optional<Isometry3>& X_WP) const {
  if (!X_WP && cell_.workpiece.name.empty()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "cell '", cell_.name,
        "' has no workpiece to place the workpiece frame: give the workpiece pose or use the "
        "base frame"));
  }
  return cell_.X_WB.inverse() * X_WP.value_or(cell_.workpiece.X_WP);
}

std::vector<std::pair<std::string, std::string>> PreparedCell::UncheckedPairs() const {
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const auto& [a, b] : world_->always_colliding_pairs()) {
    pairs.emplace_back(world_->bodies()[static_cast<size_t>(a)].name,
                       world_->bodies()[static_cast<size_t>(b)].name);
  }
  return pairs;
}

absl::StatusOr<std::unique_ptr<CollisionWorld>> PreparedCell::WorldWithWorkpiece(
    const WorkpieceOverride& workpiece) const {
  SceneDescription scene = scene_;
  BodyDescription* body = nullptr;
  for (BodyDescription& b : scene.bodies) {
    if (b.name == kWorkpieceBody) body = &b;
  }
  if (body == nullptr) {
    if (!workpiece.mesh || !workpiece.X_WP) {
      return absl::FailedPreconditionError(
          absl::StrCat("cell '", cell_.name,
                       "' has no workpiece: a workpiece for the request needs both its mesh "
                       "and its pose"));
    }
    BodyDescription added;
    added.name = kWorkpieceBody;
    added.kind = BodyKind::kWorkpiece;
    added.frame = kWorldFrame;
    scene.bodies.push_back(std::move(added));
    body = &scene.bodies.back();
  }
  if (workpiece.mesh) body->mesh = *workpiece.mesh;
  if (workpiece.X_WP) body->X_FB = *workpiece.X_WP;
  // The robot's always-touching self-pairs do not depend on the workpiece: reuse the cell's
  // instead of sampling them again (most of the cost of Create).
  for (auto& pair : UncheckedPairs()) scene.allowed_pairs.push_back(std::move(pair));
  scene.always_colliding_samples = 0;
  absl::StatusOr<std::unique_ptr<CollisionWorld>> world =
      CollisionWorld::Create(cell_.robot, scene, world_.get());
  if (!world.ok()) {
    return absl::Status(world.status().code(),
                        absl::StrCat("the request's workpiece: ", world.status().message()));
  }
  return world;
}

absl::StatusOr<std::vector<TcpSolution>> SolveTcpPose(const PreparedCell& cell, const Isometry3& X,
                                                      TcpFrame frame,
                                                      const std::optional<Isometry3>& X_WP) {
  if (!X.matrix().allFinite()) return absl::InvalidArgumentError("the TCP pose is not finite");
  Isometry3 X_BP = Isometry3::Identity();
  if (frame == TcpFrame::kWorkpiece) {
    absl::StatusOr<Isometry3> placed = cell.WorkpieceInBase(X_WP);
    if (!placed.ok()) return placed.status();
    X_BP = *placed;
  }
  const Isometry3 X_BF = X_BP * X * cell.cell().tool.X_FT.inverse();
  IkSolutions solutions;
  cell.ik().SolveAll(X_BF, &solutions);
  const RobotModel& robot = cell.cell().robot;
  const auto& margins = cell.cell().validation.joint_position_margins;
  std::vector<TcpSolution> result;
  result.reserve(static_cast<size_t>(solutions.count));
  for (int i = 0; i < solutions.count; ++i) {
    TcpSolution s;
    s.solution = solutions.solutions[static_cast<size_t>(i)];
    s.within_limits = robot.WithinLimits(s.solution.q);
    for (int j = 0; j < kDof; ++j) {
      const JointLimits& l = robot.joints()[static_cast<size_t>(j)].limits;
      const double q = s.solution.q[j], margin = margins[static_cast<size_t>(j)];
      if (q < l.lower + margin || q > l.upper - margin) s.within_margins = false;
    }
    result.push_back(s);
  }
  return result;
}

}  // namespace cellpath::core
