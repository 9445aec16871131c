#include "core/scene/collision_world.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/octree/octree.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/scene/fcl_conversions_internal.h"

namespace cellpath::core {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Bisection stops below this time step [s] or this pair displacement bound [m] and reports a
// contact there: the bound cannot prove the gap and the remaining motion is µm-level.
constexpr double kMinSubdivisionTime = 1e-5;
constexpr double kMinSubdivisionDisplacement = 1e-6;
// A query looks this far beyond what it must prove (the margin, or the group's closest) [m],
// or this many times the pair's displacement bound of the last interval when more; beyond it
// FCL prunes (the result is then only a lower bound). Small: a query capped near what it must
// prove is far cheaper than one that measures a bound lasting more states (the holder 2 mm
// over the workpiece, bench/scene_bench BM_GuaranteedAgainstDiscrete: 2 mm and 4 steps cost
// 6.0× FCL's discrete collide per state, 0.1 mm and 0.1 step 1.8×).
constexpr double kQuerySlack = 0.0001;
constexpr double kQuerySlackSteps = 0.1;
// Per pair, the slack grows up to this factor while its queries are pruned (a far pair), and
// stays at 1 once a query measures the pair within kCloseSteps displacement bounds of what
// it must prove (a close pair). Far pairs then prove enough for many states per query: 50 mm
// clear, 4.6 → 0.18 queries per state and 0.30 → 0.07 of FCL's discrete cost; the holder
// 2 mm over the workpiece 1.94 → 1.85 (bench/scene_bench BM_GuaranteedAgainstDiscrete).
constexpr double kMaxSlackScale = 64;
constexpr double kCloseSteps = 8;
// Relative error of the first, bounding query of a pair (see CollisionChecker::Impl::Measure).
constexpr double kRelativeError = 0.25;
// Clearances below the margin are measured within this [m] (then exactly near contact).
constexpr double kDistanceTolerance = 1e-4;
// The minimum clearance over the states is measured to this fraction of itself (and to
// kDistanceTolerance): a pair is skipped at a state when its bound proves it no closer
// than the smallest distance so far within that.
constexpr double kClearanceResolution = 0.01;
// What a distance d measured to that resolution says of the true one: at least this.
double ClearanceLowerBound(double d) {
  return std::min(d / (1 + kClearanceResolution), d - kDistanceTolerance);
}
// Largest clearance horizon [m]: the caps of the queries stay finite.
constexpr double kMaxHorizon = 10.0;

using Geometry = fcl::CollisionGeometryd;
using Mesh = fcl::BVHModel<fcl::OBBRSSd>;

// Static frames (world, base) are one frame, −1, for the pair rules and the bounds.
int MovingFrame(int frame) { return frame < 0 ? -1 : frame; }

// Adjacent frames (see checked_pairs() in collision_world.h): the same frame, a frame and its
// parent in the robot's tree of moving frames, or a mimic joint's frame and the frame after
// its master joint (a lever and the link its master turns, which the closed chain joins).
bool AdjacentFrames(const RobotModel& robot, int a, int b) {
  a = MovingFrame(a);
  b = MovingFrame(b);
  if (a == b) return true;
  for (int k = 0; k < 2; ++k) {
    const int child = k == 0 ? a : b, other = k == 0 ? b : a;
    if (child < 0) continue;
    if (robot.ParentFrame(child) == other) return true;
    if (child >= kDof && robot.mimic_joints()[static_cast<size_t>(child - kDof)].master == other) {
      return true;
    }
  }
  return false;
}

bool IsToolKind(BodyKind kind) {
  return kind == BodyKind::kToolHolder || kind == BodyKind::kToolCutter;
}

// Order of kinds in PairChecked: robot links, then tool parts, then static bodies.
int KindRank(BodyKind kind) {
  if (kind == BodyKind::kRobotLink) return 0;
  return IsToolKind(kind) ? 1 : 2;
}

// The pair rules of CollisionWorld (see checked_pairs() in collision_world.h).
bool PairChecked(const RobotModel& robot, const BodyInfo& a, const BodyInfo& b) {
  const bool swap = KindRank(a.kind) > KindRank(b.kind);
  const BodyInfo& first = swap ? b : a;
  const BodyInfo& second = swap ? a : b;
  const int first_rank = KindRank(first.kind), second_rank = KindRank(second.kind);
  if (first_rank == 2) return false;                      // static against static
  if (first_rank == 1 && second_rank == 1) return false;  // parts of one tool assembly
  if (second_rank < 2) {
    // Link–link or link–tool: not on the same or adjacent frames.
    return !AdjacentFrames(robot, first.frame, second.frame);
  }
  // A link or a tool part against a static body; cutting the workpiece is legal.
  return !(first.kind == BodyKind::kToolCutter && second.kind == BodyKind::kWorkpiece);
}

double PointAabbDistance(const Vector3& p, const Vector3& lo, const Vector3& hi) {
  const Vector3 d = (lo - p).cwiseMax(p - hi).cwiseMax(Vector3::Zero());
  return d.norm();
}

double AabbAabbDistance(const Vector3& lo_a, const Vector3& hi_a, const Vector3& lo_b,
                        const Vector3& hi_b) {
  const Vector3 d = (lo_b - hi_a).cwiseMax(lo_a - hi_b).cwiseMax(Vector3::Zero());
  return d.norm();
}

}  // namespace

struct CollisionWorld::Impl {
  struct Body {
    int frame = kWorldFrame;
    bool moving = false;  // rides on a moving frame of the robot (0..frame_count − 1)
    Isometry3 X_FB = Isometry3::Identity();
    Isometry3 X_WB_static = Isometry3::Identity();  // world pose of static bodies
    std::shared_ptr<Geometry> geometry;
    Vector3 center_F = Vector3::Zero();  // bounding-sphere centre in its frame [m]
    double radius = 0;                   // bounding-sphere radius [m]
    Vector3 lo_W = Vector3::Zero(), hi_W = Vector3::Zero();  // static: world AABB [m]
    // reach[f]: bound of the distance of any body point from the axis of the joint that
    // turns moving frame f (chain frames 0..5, then mimic frames), any q [m]; 0 for frames
    // that do not carry the body. Empty for static bodies.
    std::vector<double> reach;
    size_t memory_bytes = 0;  // of its tree (shared with the worlds that reuse it)
  };
  struct Pair {
    int a = -1, b = -1;
    // The relative displacement of the pair along a path is ≤ Σ_i coefficient_i·ℓ_i, ℓ_i the
    // path length of chain joint i [rad]. In the frame where the two bodies' paths of moving
    // frames meet (their lowest common frame), each body's points move by at most the sum,
    // over the frames between that one and its own, of |multiplier|·ℓ_master·reach: a chain
    // frame turns with its joint (multiplier 1), a mimic frame with |m|·ℓ of its master.
    std::array<double, kDof> coefficient{};
    // Both bodies move with the robot (links, tool): the robot's own pair, whose clearance
    // is a group of its own (MotionCheckResult::self_clearance).
    bool self = false;
  };

  const RobotModel* robot = nullptr;
  Isometry3 X_WRobotBase = Isometry3::Identity();
  std::vector<Body> bodies;
  std::vector<BodyInfo> infos;
  std::vector<Pair> pairs;
  std::vector<std::pair<int, int>> checked_pairs;
  std::vector<std::pair<int, int>> always_colliding_pairs;
  std::unordered_map<std::string, int> index_by_name;
  size_t memory_bytes = 0;
  std::string octomap_path;  // of the environment body, empty without one
  Isometry3 X_WO = Isometry3::Identity();

  // The mesh body of this world that `description` describes exactly (name, frame, pose,
  // every vertex and triangle as the tree stores them), or null.
  const Body* SameBody(const BodyDescription& description) const;
};

const CollisionWorld::Impl::Body* CollisionWorld::Impl::SameBody(
    const BodyDescription& description) const {
  const auto found = index_by_name.find(description.name);
  if (found == index_by_name.end()) return nullptr;
  const Body& body = bodies[static_cast<size_t>(found->second)];
  if (body.frame != description.frame || !(body.X_FB.matrix() == description.X_FB.matrix())) {
    return nullptr;
  }
  const auto* mesh = dynamic_cast<const fcl::BVHModel<fcl::OBBRSSd>*>(body.geometry.get());
  const TriangleMesh& m = description.mesh;
  if (mesh == nullptr || static_cast<size_t>(mesh->num_vertices) != m.vertices.size() ||
      static_cast<size_t>(mesh->num_tris) != m.triangles.size()) {
    return nullptr;
  }
  for (size_t v = 0; v < m.vertices.size(); ++v) {
    if (!(mesh->vertices[v] == internal::ToFcl(m.vertices[v]))) return nullptr;
  }
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const fcl::Triangle& triangle = mesh->tri_indices[t];
    for (int k = 0; k < 3; ++k) {
      if (triangle[k] != static_cast<size_t>(m.triangles[t][k])) return nullptr;
    }
  }
  return &body;
}

namespace {

using WorldImpl = CollisionWorld::Impl;

absl::Status ValidateMesh(const BodyDescription& body, int index) {
  const std::string where = absl::StrCat("bodies[", index, "] '", body.name, "'");
  if (body.mesh.vertices.empty() || body.mesh.triangles.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        where, " has an empty mesh (", body.mesh.vertices.size(), " vertices, ",
        body.mesh.triangles.size(), " triangles); every body needs at least one triangle"));
  }
  for (size_t v = 0; v < body.mesh.vertices.size(); ++v) {
    if (!body.mesh.vertices[v].allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, " has a non-finite vertex at index ", v));
    }
  }
  const int n = static_cast<int>(body.mesh.vertices.size());
  for (size_t t = 0; t < body.mesh.triangles.size(); ++t) {
    for (int corner : body.mesh.triangles[t]) {
      if (corner < 0 || corner >= n) {
        return absl::InvalidArgumentError(absl::StrCat(where, " triangle ", t, " refers to vertex ",
                                                       corner, ", outside [0, ", n, ")"));
      }
    }
  }
  if (!body.X_FB.matrix().allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(where, " has a non-finite pose X_FB"));
  }
  return absl::OkStatus();
}

// The pose of moving frame `frame` in its parent frame at angle 0, and its joint's axis.
const Isometry3& FrameJointPose(const RobotModel& robot, int frame) {
  if (frame < kDof) return robot.joints()[static_cast<size_t>(frame)].X_PJ;
  return robot.mimic_joints()[static_cast<size_t>(frame - kDof)].X_PJ;
}
Vector3 FrameAxis(const RobotModel& robot, int frame) {
  if (frame < kDof) return robot.joints()[static_cast<size_t>(frame)].axis.normalized();
  return robot.mimic_joints()[static_cast<size_t>(frame - kDof)].axis.normalized();
}

// Bounding sphere, axis reach and (static) world AABB of body points given in its frame F.
void ComputeBounds(const RobotModel& robot, const std::vector<Vector3>& points_F,
                   WorldImpl::Body* body) {
  Vector3 lo = Vector3::Constant(kInfinity), hi = Vector3::Constant(-kInfinity);
  for (const Vector3& p : points_F) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  body->center_F = 0.5 * (lo + hi);
  double radius = 0, origin_radius = 0, axis_radius = 0;
  const int frame = body->frame;
  const Vector3 axis = frame >= 0 ? FrameAxis(robot, frame) : Vector3::UnitZ();
  for (const Vector3& p : points_F) {
    radius = std::max(radius, (p - body->center_F).norm());
    origin_radius = std::max(origin_radius, p.norm());
    axis_radius = std::max(axis_radius, (p - p.dot(axis) * axis).norm());
  }
  body->radius = radius;
  body->reach.clear();
  if (frame >= 0) {
    // The axis of the joint that turns frame g passes through the origin of g; a frame's
    // origin is |t| from its parent's (t the translation of its joint's X_PJ), whatever q
    // is: the points are within origin_radius + Σ|t| of the origin of every frame above.
    body->reach.assign(static_cast<size_t>(robot.frame_count()), 0.0);
    body->reach[static_cast<size_t>(frame)] = axis_radius;
    double chain = 0;
    for (int f = frame; robot.ParentFrame(f) >= 0; f = robot.ParentFrame(f)) {
      chain += FrameJointPose(robot, f).translation().norm();
      body->reach[static_cast<size_t>(robot.ParentFrame(f))] = chain + origin_radius;
    }
  } else {
    Vector3 lo_W = Vector3::Constant(kInfinity), hi_W = Vector3::Constant(-kInfinity);
    for (const Vector3& p : points_F) {
      // points_F are in F; X_WB_static = X_WF·X_FB, so X_WF = X_WB_static·X_FB⁻¹.
      const Vector3 p_W = body->X_WB_static * (body->X_FB.inverse() * p);
      lo_W = lo_W.cwiseMin(p_W);
      hi_W = hi_W.cwiseMax(p_W);
    }
    body->lo_W = lo_W;
    body->hi_W = hi_W;
  }
}

// The pair's displacement coefficients per chain joint (Impl::Pair::coefficient).
std::array<double, kDof> PairCoefficients(const RobotModel& robot, const WorldImpl::Body& a,
                                          const WorldImpl::Body& b) {
  std::array<double, kDof> coefficient{};
  // The frames above a (a itself included), then the first of b's that is one of them.
  const auto above = [&](int frame, int ancestor) {
    for (int f = frame; f >= 0; f = robot.ParentFrame(f)) {
      if (f == ancestor) return true;
    }
    return ancestor < 0;
  };
  int common = MovingFrame(b.frame);
  while (common >= 0 && !above(MovingFrame(a.frame), common)) common = robot.ParentFrame(common);
  for (const WorldImpl::Body* body : {&a, &b}) {
    for (int f = MovingFrame(body->frame); f >= 0 && f != common; f = robot.ParentFrame(f)) {
      int master = f;
      double multiplier = 1;
      if (f >= kDof) {
        const MimicJoint& m = robot.mimic_joints()[static_cast<size_t>(f - kDof)];
        master = m.master;
        multiplier = std::abs(m.multiplier);
      }
      coefficient[static_cast<size_t>(master)] += multiplier * body->reach[static_cast<size_t>(f)];
    }
  }
  return coefficient;
}

// OctoMap's library prints progress ("Reading binary octree type …") to std::cerr; keep the
// tool's output clean while it reads.
class QuietStandardError {
 public:
  QuietStandardError() : saved_(std::cerr.rdbuf(&sink_)) {}
  ~QuietStandardError() { std::cerr.rdbuf(saved_); }
  QuietStandardError(const QuietStandardError&) = delete;
  QuietStandardError& operator=(const QuietStandardError&) = delete;

 private:
  std::stringbuf sink_;
  std::streambuf* saved_;
};

absl::StatusOr<std::shared_ptr<const octomap::OcTree>> ReadOctomap(const std::string& path) {
  const QuietStandardError quiet;
  if (!std::ifstream(path).good()) {
    return absl::NotFoundError(
        absl::StrCat("octomap_path '", path, "' does not exist or cannot be read"));
  }
  const bool binary = path.size() >= 3 && path.compare(path.size() - 3, 3, ".bt") == 0;
  const bool full = path.size() >= 3 && path.compare(path.size() - 3, 3, ".ot") == 0;
  try {
    if (binary) {
      auto tree = std::make_shared<octomap::OcTree>(0.1);
      if (!tree->readBinary(path)) {
        return absl::InvalidArgumentError(
            absl::StrCat("octomap_path '", path, "' is not a readable binary OctoMap (.bt)"));
      }
      return std::shared_ptr<const octomap::OcTree>(std::move(tree));
    }
    if (full) {
      std::unique_ptr<octomap::AbstractOcTree> abstract(octomap::AbstractOcTree::read(path));
      if (abstract == nullptr) {
        return absl::InvalidArgumentError(
            absl::StrCat("octomap_path '", path, "' is not a readable OctoMap (.ot)"));
      }
      auto* tree = dynamic_cast<octomap::OcTree*>(abstract.get());
      if (tree == nullptr) {
        return absl::InvalidArgumentError(absl::StrCat("octomap_path '", path, "' holds a ",
                                                       abstract->getTreeType(),
                                                       ", not an occupancy OcTree"));
      }
      abstract.release();
      return std::shared_ptr<const octomap::OcTree>(tree);
    }
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("octomap_path '", path, "' could not be read: ", e.what()));
  }
  return absl::InvalidArgumentError(
      absl::StrCat("octomap_path '", path, "' must end in .bt or .ot"));
}

}  // namespace

CollisionWorld::CollisionWorld(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
CollisionWorld::~CollisionWorld() = default;

const std::vector<BodyInfo>& CollisionWorld::bodies() const { return impl_->infos; }

int CollisionWorld::FindBody(const std::string& name) const {
  auto it = impl_->index_by_name.find(name);
  return it == impl_->index_by_name.end() ? -1 : it->second;
}

const std::vector<std::pair<int, int>>& CollisionWorld::always_colliding_pairs() const {
  return impl_->always_colliding_pairs;
}

const std::vector<std::pair<int, int>>& CollisionWorld::checked_pairs() const {
  return impl_->checked_pairs;
}

size_t CollisionWorld::memory_bytes() const { return impl_->memory_bytes; }

absl::StatusOr<std::unique_ptr<CollisionWorld>> CollisionWorld::Create(
    const RobotModel& robot, const SceneDescription& scene, const CollisionWorld* reuse,
    const Interrupt* interrupt) {
  auto impl = std::make_unique<Impl>();
  impl->robot = &robot;
  impl->X_WRobotBase = scene.X_WB;
  if (!scene.X_WB.matrix().allFinite() || !scene.X_WO.matrix().allFinite()) {
    return absl::InvalidArgumentError("scene X_WB and X_WO must be finite poses");
  }
  // Bounds depend on the robot (axis reach) and static poses on X_WB.
  if (reuse != nullptr && (reuse->impl_->robot != &robot ||
                           !(reuse->impl_->X_WRobotBase.matrix() == scene.X_WB.matrix()))) {
    reuse = nullptr;
  }

  for (size_t index = 0; index < scene.bodies.size(); ++index) {
    if (interrupt != nullptr) {
      if (absl::Status s = interrupt->Check("collision world"); !s.ok()) return s;
    }
    const BodyDescription& description = scene.bodies[index];
    const int i = static_cast<int>(index);
    if (description.name.empty()) {
      return absl::InvalidArgumentError(absl::StrCat("bodies[", i, "] has an empty name"));
    }
    if (impl->index_by_name.count(description.name) != 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("bodies[", i, "] name '", description.name, "' is used twice"));
    }
    if (description.frame != kWorldFrame && description.frame != kBaseFrame &&
        (description.frame < 0 || description.frame >= robot.frame_count())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "bodies[", i, "] '", description.name, "' frame must be kWorldFrame (", kWorldFrame,
          "), kBaseFrame (", kBaseFrame, ") or a moving frame of the robot, 0..",
          robot.frame_count() - 1, ", got ", description.frame));
    }
    if (absl::Status status = ValidateMesh(description, i); !status.ok()) return status;

    const Impl::Body* same = reuse != nullptr ? reuse->impl_->SameBody(description) : nullptr;
    if (same != nullptr) {  // its tree and bounds, shared
      impl->memory_bytes += same->memory_bytes;
      impl->index_by_name[description.name] = i;
      impl->infos.push_back(BodyInfo{description.name, description.kind, description.frame,
                                     static_cast<int>(description.mesh.triangles.size())});
      impl->bodies.push_back(*same);
      continue;
    }
    Impl::Body body;
    body.frame = description.frame;
    body.moving = description.frame >= 0;
    body.X_FB = description.X_FB;
    if (description.frame == kBaseFrame) body.X_WB_static = scene.X_WB * description.X_FB;
    if (description.frame == kWorldFrame) body.X_WB_static = description.X_FB;

    std::vector<fcl::Vector3d> vertices;
    std::vector<Vector3> points_F;
    vertices.reserve(description.mesh.vertices.size());
    points_F.reserve(description.mesh.vertices.size());
    for (const Vector3& v : description.mesh.vertices) {
      vertices.push_back(internal::ToFcl(v));
      points_F.push_back(description.X_FB * v);
    }
    std::vector<fcl::Triangle> triangles;
    triangles.reserve(description.mesh.triangles.size());
    for (const auto& t : description.mesh.triangles) triangles.emplace_back(t[0], t[1], t[2]);
    try {
      auto mesh = std::make_shared<Mesh>();
      if (mesh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size())) !=
              fcl::BVH_OK ||
          mesh->addSubModel(vertices, triangles) != fcl::BVH_OK ||
          mesh->endModel() != fcl::BVH_OK) {
        return absl::InternalError(absl::StrCat("bodies[", i, "] '", description.name,
                                                "': building its bounding-volume tree failed"));
      }
      mesh->computeLocalAABB();
      // BVHModel::memUsage returns a status in FCL 0.7, not the size: count it here (nodes,
      // triangles, vertices, the builder's primitive index array, the model object).
      const size_t bvs = static_cast<size_t>(mesh->getNumBVs());
      body.memory_bytes = bvs * sizeof(fcl::BVNode<fcl::OBBRSSd>) +
                          triangles.size() * (sizeof(fcl::Triangle) + sizeof(unsigned int)) +
                          vertices.size() * sizeof(fcl::Vector3d) + sizeof(Mesh);
      impl->memory_bytes += body.memory_bytes;
      body.geometry = std::move(mesh);
    } catch (const std::exception& e) {
      return absl::InternalError(
          absl::StrCat("bodies[", i, "] '", description.name,
                       "': building its bounding-volume tree failed: ", e.what()));
    }
    ComputeBounds(robot, points_F, &body);

    impl->index_by_name[description.name] = i;
    impl->infos.push_back(BodyInfo{description.name, description.kind, description.frame,
                                   static_cast<int>(description.mesh.triangles.size())});
    impl->bodies.push_back(std::move(body));
  }

  impl->octomap_path = scene.octomap_path;
  impl->X_WO = scene.X_WO;
  const bool same_octomap = reuse != nullptr && !scene.octomap_path.empty() &&
                            reuse->impl_->octomap_path == scene.octomap_path &&
                            reuse->impl_->X_WO.matrix() == scene.X_WO.matrix();
  if (same_octomap) {  // its octree and bounds, shared (the last body of `reuse`)
    const Impl& r = *reuse->impl_;
    std::string name = "environment";
    while (impl->index_by_name.count(name) != 0) name += "_octomap";
    impl->memory_bytes += r.bodies.back().memory_bytes;
    impl->index_by_name[name] = static_cast<int>(impl->bodies.size());
    impl->infos.push_back(
        BodyInfo{name, BodyKind::kEnvironment, kWorldFrame, r.infos.back().triangles});
    impl->bodies.push_back(r.bodies.back());
  } else if (!scene.octomap_path.empty()) {
    absl::StatusOr<std::shared_ptr<const octomap::OcTree>> tree = ReadOctomap(scene.octomap_path);
    if (!tree.ok()) return tree.status();
    std::vector<Vector3> points_O;  // occupied voxel corners, in the OctoMap frame
    size_t occupied = 0;
    for (auto it = (*tree)->begin_leafs(), end = (*tree)->end_leafs(); it != end; ++it) {
      if (!(*tree)->isNodeOccupied(*it)) continue;
      ++occupied;
      const double half = 0.5 * it.getSize();
      const Vector3 c(it.getX(), it.getY(), it.getZ());
      for (int corner = 0; corner < 8; ++corner) {
        points_O.push_back(
            c + half * Vector3(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1));
      }
    }
    if (occupied == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("octomap_path '", scene.octomap_path, "' has no occupied voxels"));
    }
    std::string name = "environment";
    while (impl->index_by_name.count(name) != 0) name += "_octomap";
    Impl::Body body;
    body.frame = kWorldFrame;
    body.X_FB = scene.X_WO;
    body.X_WB_static = scene.X_WO;
    try {
      auto octree = std::make_shared<fcl::OcTreed>(*tree);
      octree->computeLocalAABB();
      body.geometry = std::move(octree);
    } catch (const std::exception& e) {
      return absl::InternalError(
          absl::StrCat("octomap_path '", scene.octomap_path,
                       "': building the collision octree failed: ", e.what()));
    }
    // Honest size: octomap's own node count × node size, plus FCL's wrapper.
    body.memory_bytes = (*tree)->memoryUsage() + sizeof(fcl::OcTreed);
    impl->memory_bytes += body.memory_bytes;
    std::vector<Vector3> points_F;
    points_F.reserve(points_O.size());
    for (const Vector3& p : points_O) points_F.push_back(scene.X_WO * p);
    ComputeBounds(robot, points_F, &body);
    const int index = static_cast<int>(impl->bodies.size());
    impl->index_by_name[name] = index;
    impl->infos.push_back(
        BodyInfo{name, BodyKind::kEnvironment, kWorldFrame, static_cast<int>(occupied)});
    impl->bodies.push_back(std::move(body));
  }

  // Allowed pairs by name.
  std::vector<std::pair<int, int>> allowed;
  for (size_t k = 0; k < scene.allowed_pairs.size(); ++k) {
    const auto& [first, second] = scene.allowed_pairs[k];
    const int a = impl->index_by_name.count(first) ? impl->index_by_name[first] : -1;
    const int b = impl->index_by_name.count(second) ? impl->index_by_name[second] : -1;
    if (a < 0 || b < 0) {
      return absl::NotFoundError(absl::StrCat("allowed_pairs[", k, "] names body '",
                                              a < 0 ? first : second,
                                              "', which the scene does not have"));
    }
    allowed.emplace_back(std::min(a, b), std::max(a, b));
  }

  const int n = static_cast<int>(impl->bodies.size());
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!PairChecked(robot, impl->infos[a], impl->infos[b])) continue;
      if (std::find(allowed.begin(), allowed.end(), std::make_pair(a, b)) != allowed.end()) {
        continue;
      }
      Impl::Pair pair;
      pair.a = a;
      pair.b = b;
      pair.self = impl->bodies[a].moving && impl->bodies[b].moving;
      pair.coefficient = PairCoefficients(robot, impl->bodies[a], impl->bodies[b]);
      impl->pairs.push_back(pair);
      impl->checked_pairs.emplace_back(a, b);
    }
  }
  std::unique_ptr<CollisionWorld> world(new CollisionWorld(std::move(impl)));
  if (scene.always_colliding_samples > 0) {
    if (absl::Status s = RemoveAlwaysColliding(scene, interrupt, world.get()); !s.ok()) return s;
  }
  return world;
}

absl::Status CollisionWorld::RemoveAlwaysColliding(const SceneDescription& scene,
                                                   const Interrupt* interrupt,
                                                   CollisionWorld* world) {
  Impl& impl = *world->impl_;
  const auto& joints = impl.robot->joints();
  std::vector<int> hits(impl.pairs.size(), 0);
  std::mt19937 rng(20261212);  // seeded: the same cell always gives the same pairs
  {
    CollisionChecker checker(*world);
    std::vector<Contact> contacts;
    for (int sample = 0; sample < scene.always_colliding_samples; ++sample) {
      if (interrupt != nullptr) {
        if (absl::Status s = interrupt->Check("collision world"); !s.ok()) return s;
      }
      Joints q;
      for (int j = 0; j < kDof; ++j) {
        const double lower = std::max(joints[j].limits.lower, -2 * std::numbers::pi);
        const double upper = std::min(joints[j].limits.upper, 2 * std::numbers::pi);
        q[j] = std::uniform_real_distribution<double>(lower, upper)(rng);
      }
      contacts.clear();
      checker.CheckState(q, 0.0, &contacts);
      for (const Contact& c : contacts) {
        const auto key = std::make_pair(std::min(c.body_a, c.body_b), std::max(c.body_a, c.body_b));
        for (size_t p = 0; p < impl.pairs.size(); ++p) {
          if (std::make_pair(impl.pairs[p].a, impl.pairs[p].b) == key) ++hits[p];
        }
      }
    }
  }
  std::vector<Impl::Pair> kept;
  std::vector<std::pair<int, int>> checked;
  for (size_t p = 0; p < impl.pairs.size(); ++p) {
    const Impl::Pair& pair = impl.pairs[p];
    const bool self = impl.bodies[pair.a].moving && impl.bodies[pair.b].moving;
    if (self && hits[p] == scene.always_colliding_samples) {
      impl.always_colliding_pairs.emplace_back(pair.a, pair.b);
      continue;
    }
    kept.push_back(pair);
    checked.emplace_back(pair.a, pair.b);
  }
  impl.pairs = std::move(kept);
  impl.checked_pairs = std::move(checked);
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------
// CollisionChecker

struct CollisionChecker::Impl {
  explicit Impl(const CollisionWorld::Impl& w) : world(w) {
    const size_t n = world.bodies.size();
    X_Bj.resize(static_cast<size_t>(world.robot->frame_count()));
    X_W.resize(n);
    center_W.resize(n);
    for (size_t b = 0; b < n; ++b) {
      X_W[b] = world.bodies[b].X_WB_static;
      center_W[b] = X_W[b] * (world.bodies[b].X_FB.inverse() * world.bodies[b].center_F);
    }
    X_W_sub = X_W;
    lower_bound.resize(world.pairs.size());
    slack_scale.resize(world.pairs.size());
    closest_order.reserve(world.pairs.size());
    for (fcl::DistanceRequestd* request :
         {&bound_request, &clearance_request, &tolerance_request, &exact_request}) {
      request->enable_nearest_points = true;
      request->enable_signed_distance = false;
    }
    // FCL prunes a pair of bounding volumes at distance c when c ≥ d − abs_err and
    // c·(1 + rel_err) ≥ d (d the best so far): one condition is made always true.
    bound_request.rel_err = kRelativeError;
    bound_request.abs_err = kInfinity;
    clearance_request.rel_err = kClearanceResolution;
    clearance_request.abs_err = kInfinity;
    tolerance_request.rel_err = kInfinity;
    tolerance_request.abs_err = kDistanceTolerance;
  }

  // World poses of every moving body at q into *X (static entries are left as they are).
  void Poses(const Joints& q, std::vector<Isometry3>* X, std::vector<Vector3>* centers) {
    world.robot->LinkFrames(q, X_Bj);
    for (size_t b = 0; b < world.bodies.size(); ++b) {
      const CollisionWorld::Impl::Body& body = world.bodies[b];
      if (!body.moving) continue;
      const Isometry3 X_WF = world.X_WRobotBase * X_Bj[body.frame];
      (*X)[b] = X_WF * body.X_FB;
      if (centers != nullptr) (*centers)[b] = X_WF * body.center_F;
    }
  }

  // Lower bound of the distance of the pair from bounding spheres / static AABBs [m].
  // FCL's discrete collide of the pair at the poses X_W: yes or no, a throw inside FCL
  // counting as a contact (as in Measure).
  bool Collides(const CollisionWorld::Impl::Pair& pair) {
    collision_result.clear();
    try {
      fcl::collide(world.bodies[pair.a].geometry.get(), internal::ToFcl(X_W[pair.a]),
                   world.bodies[pair.b].geometry.get(), internal::ToFcl(X_W[pair.b]),
                   discrete_request, collision_result);
      return collision_result.isCollision();
    } catch (const std::exception&) {
      return true;
    }
  }

  double CheapBound(const CollisionWorld::Impl::Pair& pair) const {
    const auto& a = world.bodies[pair.a];
    const auto& b = world.bodies[pair.b];
    if (a.moving && b.moving) {
      return (center_W[pair.a] - center_W[pair.b]).norm() - a.radius - b.radius;
    }
    if (a.moving) return PointAabbDistance(center_W[pair.a], b.lo_W, b.hi_W) - a.radius;
    if (b.moving) return PointAabbDistance(center_W[pair.b], a.lo_W, a.hi_W) - b.radius;
    return AabbAabbDistance(a.lo_W, a.hi_W, b.lo_W, b.hi_W);
  }

  // One FCL distance query into *result (which it only lowers). False when FCL threw.
  // FCL moves a mesh pair's nearest points from the first body's frame into the world at the
  // end of every query whose result names that pair (result.o1, o2), whether or not this
  // query found them: a staged query that does not improve on the last one would move
  // world points again. So o1 and o2 are cleared first and the points, already in the world,
  // are left alone unless this query sets them anew (Measure keeps o1 for the swap).
  bool Run(const CollisionWorld::Impl::Pair& pair, const std::vector<Isometry3>& X,
           const fcl::DistanceRequestd& request, fcl::DistanceResultd* result) const {
    result->o1 = nullptr;
    result->o2 = nullptr;
    try {
      fcl::distance(world.bodies[pair.a].geometry.get(), internal::ToFcl(X[pair.a]),
                    world.bodies[pair.b].geometry.get(), internal::ToFcl(X[pair.b]), request,
                    *result);
    } catch (const std::exception&) {
      return false;
    }
    return true;
  }

  // A lower bound of the pair's distance at poses X [m]. FCL prunes everything at or beyond
  // `cap` (the bound is then at least the cap). Staged with FCL's error bounds (a pruned bounding-
  // volume pair is at least d/(1 + rel_err) and at least d − abs_err away): a query with
  // kRelativeError answers pairs that are clearly beyond `margin` and `measure_below` (a
  // negative value asks for nothing more); one beyond the margin only is measured to
  // kClearanceResolution (for the closest pair); otherwise one within kDistanceTolerance; when that
  // is ≤ kDistanceTolerance (a contact is possible) or in the band just above the margin, an
  // exact one (`exact_only` goes there at once). *measured
  // tells whether *contact holds a measured pair of witness points (world) and its distance,
  // at most kDistanceTolerance above the true distance and exact near contact; 0 is contact.
  // FCL 0.7 gives 0 for intersecting mesh triangles and a negative value from GJK for an
  // octree box penetrating a triangle; both count as 0. A throw inside FCL counts as a
  // contact (conservative).
  double Measure(const CollisionWorld::Impl::Pair& pair, const std::vector<Isometry3>& X,
                 double cap, double margin, bool exact_only, Contact* contact, bool* measured,
                 double measure_below = -1) {
    // FCL prunes a pair of bounding volumes at distance c when c·(1 + rel_err) ≥ d and
    // c ≥ d − abs_err, d the smallest distance so far (at first the result's start): a
    // query that measured nothing proves only max(d/(1 + rel_err), d − abs_err). The
    // relative first stage starts at cap·(1 + kRelativeError), so that pruning everything
    // there proves the cap.
    fcl::DistanceResultd result(exact_only ? cap : cap * (1 + kRelativeError));
    contact->body_a = pair.a;
    contact->body_b = pair.b;
    *measured = true;
    // The first object of the query that last set the nearest points (Run clears o1).
    const fcl::CollisionGeometryd* first = nullptr;
    const fcl::DistanceRequestd* last = &exact_request;  // the request of the last query
    const auto run = [&](const fcl::DistanceRequestd& request) {
      last = &request;
      if (!Run(pair, X, request, &result)) return false;
      if (result.o1 != nullptr) first = result.o1;
      return true;
    };
    auto finish = [&](double d) {
      contact->distance = d;
      contact->p_a = internal::FromFcl(result.nearest_points[0]);
      contact->p_b = internal::FromFcl(result.nearest_points[1]);
      // The octree leaf may come back as o1 or o2: put each point on its own body.
      if (first != world.bodies[pair.a].geometry.get()) std::swap(contact->p_a, contact->p_b);
      if (d <= 0 && (IsOctree(pair.a) || IsOctree(pair.b))) OctreeContactPoint(pair, X, contact);
    };
    auto failed = [&]() {
      contact->distance = 0;
      contact->p_a = X[pair.a].translation();
      contact->p_b = X[pair.b].translation();
      return 0.0;
    };
    // A result at or beyond the cap: FCL pruned everything below it, nothing was measured;
    // the pair is at least what the last query's pruning proves (at least the cap after the
    // first stage, at least cap − kDistanceTolerance after the tolerance stage).
    auto pruned = [&]() {
      *measured = false;
      const double d = result.min_distance;
      return std::max(d / (1 + last->rel_err), d - last->abs_err);
    };
    if (!exact_only) {
      if (!run(bound_request)) return failed();
      if (result.min_distance >= cap) return pruned();
      double d = std::max(result.min_distance, 0.0);
      if (d <= 0) {
        finish(0);
        return 0;
      }
      const double bound = d / (1 + kRelativeError);
      if (bound > margin && bound > measure_below) {
        *measured = false;
        return bound;
      }
      if (bound > margin) {
        // Beyond the margin but perhaps the closest pair: measured to its resolution.
        const bool relative = kClearanceResolution * bound > kDistanceTolerance;
        if (!run(relative ? clearance_request : tolerance_request)) return failed();
        if (result.min_distance >= cap) return pruned();
        d = std::max(result.min_distance, 0.0);
        finish(d);
        return relative ? d / (1 + kClearanceResolution) : d - kDistanceTolerance;
      }
      if (!run(tolerance_request)) return failed();
      if (result.min_distance >= cap) return pruned();
      d = std::max(result.min_distance, 0.0);
      if (d > kDistanceTolerance && !(d >= margin && d < margin + kDistanceTolerance)) {
        finish(d);
        return d - kDistanceTolerance;
      }
    }
    if (!run(exact_request)) return failed();
    if (result.min_distance >= cap) return pruned();
    const double d = std::max(result.min_distance, 0.0);
    finish(d);
    return d;
  }

  bool IsOctree(int body) const {
    return world.bodies[static_cast<size_t>(body)].geometry->getObjectType() == fcl::OT_OCTREE;
  }

  // An octree box penetrating a triangle: FCL's distance query gives no nearest points (GJK
  // reports the penetration without them), so the witness of the contact is a contact point
  // of a collision query (world frame), on both bodies. Unchanged when that finds none.
  void OctreeContactPoint(const CollisionWorld::Impl::Pair& pair, const std::vector<Isometry3>& X,
                          Contact* contact) {
    collision_result.clear();
    try {
      fcl::collide(world.bodies[pair.a].geometry.get(), internal::ToFcl(X[pair.a]),
                   world.bodies[pair.b].geometry.get(), internal::ToFcl(X[pair.b]),
                   collision_request, collision_result);
    } catch (const std::exception&) {
      return;
    }
    if (collision_result.numContacts() == 0) return;
    const Vector3 p = internal::FromFcl(collision_result.getContact(0).pos);
    contact->p_a = p;
    contact->p_b = p;
  }

  // Per-joint path length bound [rad] between q0 and q1 with midpoint qm: the two chords
  // plus half the second difference (covers a turning point inside a locally quadratic path).
  static Joints PathLength(const Joints& q0, const Joints& qm, const Joints& q1) {
    return (qm - q0).cwiseAbs() + (q1 - qm).cwiseAbs() + 0.5 * (q0 - 2 * qm + q1).cwiseAbs();
  }

  static double Displacement(const CollisionWorld::Impl::Pair& pair, const Joints& length) {
    double d = 0;
    for (int i = 0; i < kDof; ++i) d += pair.coefficient[i] * length[i];
    return d;
  }

  Joints StateAt(double t, const Joints& q0, double t0, const Joints& q1, double t1) const {
    if (state_at != nullptr) return state_at(context, t);
    const double u = t1 > t0 ? (t - t0) / (t1 - t0) : 0.0;
    return q0 + u * (q1 - q0);
  }

  void AddFinding(double t, const Contact& contact) {
    motion->findings.push_back(MotionCheckResult::Finding{t, contact});
  }

  // A measured distance of pair p at a state: the smallest so far of its group is the
  // group's closest pair (see CheckMotion).
  void ConsiderClosest(int p, const Contact& c) {
    Contact& closest = groups[GroupOf(p)].closest;
    if (c.distance < closest.distance) closest = c;
  }
  int GroupOf(int p) const { return world.pairs[static_cast<size_t>(p)].self ? 1 : 0; }

  // Measure() of pair p at a state (time t) with poses X, counted, with the findings below
  // the margin updated and, at checked states (`state`), the closest pair. Returns the lower
  // bound.
  double MeasureAt(int p, double t, const std::vector<Isometry3>& X, double cap, double margin,
                   bool exact_only, bool state) {
    Contact contact;
    bool measured = false;
    const double bound = Measure(world.pairs[p], X, cap, std::max(margin, 0.0), exact_only,
                                 &contact, &measured, state ? measure_below(GroupOf(p)) : -1.0);
    ++motion->exact_queries;
    if (measured && state) ConsiderClosest(p, contact);
    if (measured && (contact.distance < margin || contact.distance <= 0)) AddFinding(t, contact);
    return bound;
  }

  // Pairs of group g that may be closer than this at a state are measured there: the
  // group's smallest distance so far within kClearanceResolution and kDistanceTolerance,
  // once it is below the group's horizon; the horizon before (negative: only the margin
  // counts).
  double measure_below(int g) const {
    const Group& group = groups[static_cast<size_t>(g)];
    if (!(group.closest.distance < group.horizon)) return group.horizon;
    return ClearanceLowerBound(group.closest.distance);
  }

  // Proves the pair apart on [t0, t1] (distances d0, d1 at the ends, qm the state at the
  // midpoint) or finds a contact in it. Returns true when a contact was reported.
  bool Subdivide(int p, double t0, const Joints& q0, double d0, double t1, const Joints& q1,
                 double d1, const Joints& qm) {
    const auto& pair = world.pairs[p];
    const double tm = 0.5 * (t0 + t1);
    ++motion->subdivisions;
    Poses(qm, &X_W_sub, nullptr);
    // Margin 0 here: between states only contacts are findings.
    const double dm = MeasureAt(p, tm, X_W_sub, kInfinity, 0.0, false, false);
    if (dm <= 0) return true;
    const double quarter = 0.25 * (t1 - t0);
    const Joints q_left = StateAt(t0 + quarter, q0, t0, q1, t1);
    const Joints q_right = StateAt(tm + quarter, q0, t0, q1, t1);
    const double left = Displacement(pair, PathLength(q0, q_left, qm));
    const double right = Displacement(pair, PathLength(qm, q_right, q1));
    const bool stop = tm - t0 < kMinSubdivisionTime;
    for (int half = 0; half < 2; ++half) {
      const double da = half == 0 ? d0 : dm, db = half == 0 ? dm : d1;
      const double displacement = half == 0 ? left : right;
      if (da + db > displacement) continue;  // both ends' bounds overlap: no contact inside
      if (stop || displacement < kMinSubdivisionDisplacement) {
        // µm-level: report the contact at the closer end, with that query's witness points.
        const double t = half == 0 ? (d0 < dm ? t0 : tm) : (dm < d1 ? tm : t1);
        const Joints& q = half == 0 ? (d0 < dm ? q0 : qm) : (dm < d1 ? qm : q1);
        Poses(q, &X_W_sub, nullptr);
        Contact contact;
        bool measured = false;
        Measure(pair, X_W_sub, kInfinity, 0.0, true, &contact, &measured);
        ++motion->exact_queries;
        contact.distance = 0;
        AddFinding(t, contact);
        return true;
      }
      const bool found = half == 0 ? Subdivide(p, t0, q0, d0, tm, qm, dm, q_left)
                                   : Subdivide(p, tm, qm, dm, t1, q1, d1, q_right);
      if (found) return true;
    }
    return false;
  }

  const CollisionWorld::Impl& world;
  std::vector<Isometry3> X_Bj;  // every moving frame of the robot (LinkFrames)
  std::vector<Isometry3> X_W, X_W_sub;
  std::vector<Vector3> center_W;
  std::vector<double> lower_bound;
  std::vector<double> slack_scale;
  fcl::DistanceRequestd bound_request, clearance_request, tolerance_request, exact_request;
  fcl::CollisionRequestd collision_request{1, true};  // one contact, with its point
  fcl::CollisionRequestd discrete_request{1, false};  // CountCollidingPairs: yes or no
  fcl::CollisionResultd collision_result;
  size_t last_contact = static_cast<size_t>(-1);  // FirstContact's last touching pair

  // Per CheckMotion call.
  MotionCheckResult* motion = nullptr;
  StateFunction state_at = nullptr;
  const void* context = nullptr;
  // The clearance groups of this call: [0] pairs with a body of the cell, [1] the robot's
  // own pairs.
  struct Group {
    double horizon = -1;  // [m] (negative: none)
    Contact closest;      // the closest pair measured at the states so far
  };
  std::array<Group, 2> groups;
  std::vector<int> closest_order;  // scratch: the pairs of the first state, nearest first
};

CollisionChecker::CollisionChecker(const CollisionWorld& world)
    : impl_(std::make_unique<Impl>(world.impl())) {}
CollisionChecker::~CollisionChecker() = default;

void CollisionChecker::CheckState(const Joints& q, double margin, std::vector<Contact>* contacts) {
  contacts->clear();
  Impl& m = *impl_;
  m.Poses(q, &m.X_W, &m.center_W);
  // Exact below the margin is all a state check needs (a tiny cap for margin 0: contacts).
  const double cap = std::max(margin, 1e-9);
  for (const auto& pair : m.world.pairs) {
    if (m.CheapBound(pair) > cap) continue;
    Contact contact;
    bool measured = false;
    m.Measure(pair, m.X_W, cap, std::max(margin, 0.0), true, &contact, &measured);
    if (measured && (contact.distance < margin || contact.distance <= 0)) {
      contacts->push_back(contact);
    }
  }
}

int CollisionChecker::CountCollidingPairs(const Joints& q) {
  Impl& m = *impl_;
  m.Poses(q, &m.X_W, nullptr);
  int colliding = 0;
  for (const auto& pair : m.world.pairs) colliding += m.Collides(pair) ? 1 : 0;
  return colliding;
}

bool CollisionChecker::FirstContact(const Joints& q, int* body_a, int* body_b) {
  Impl& m = *impl_;
  m.Poses(q, &m.X_W, &m.center_W);
  const auto touches = [&](const CollisionWorld::Impl::Pair& pair) {
    return m.CheapBound(pair) <= 0 && m.Collides(pair);
  };
  // The pair that touched last first: neighbouring states of a map touch alike.
  const size_t count = m.world.pairs.size();
  if (m.last_contact < count && touches(m.world.pairs[m.last_contact])) {
    *body_a = m.world.pairs[m.last_contact].a;
    *body_b = m.world.pairs[m.last_contact].b;
    return true;
  }
  for (size_t p = 0; p < count; ++p) {
    if (p == m.last_contact || !touches(m.world.pairs[p])) continue;
    m.last_contact = p;
    *body_a = m.world.pairs[p].a;
    *body_b = m.world.pairs[p].b;
    return true;
  }
  return false;
}

void CollisionChecker::CheckMotion(std::span<const CheckedState> states, StateFunction state_at,
                                   const void* context, double margin, MotionCheckResult* result,
                                   const Interrupt* interrupt, const ClearanceHorizons& horizons) {
  Impl& m = *impl_;
  result->findings.clear();
  result->closest = Contact{};
  result->closest.distance = kInfinity;
  for (ClearanceMinimum* c : {&result->clearance, &result->self_clearance}) *c = ClearanceMinimum{};
  result->exact_queries = result->skipped_by_bound = result->subdivisions = 0;
  if (states.empty() || m.world.pairs.empty()) return;
  m.motion = result;
  m.state_at = state_at;
  m.context = context;
  const double floor_margin = std::max(margin, 0.0);
  // Nothing is measured beyond kMaxHorizon; a horizon at or below the margin adds nothing.
  const double horizon[2] = {horizons.cell, horizons.self};
  for (int g = 0; g < 2; ++g) {
    m.groups[g].horizon = horizon[g] > floor_margin ? std::min(horizon[g], kMaxHorizon) : -1.0;
    m.groups[g].closest = Contact{};
    m.groups[g].closest.distance = kInfinity;
  }

  const size_t pair_count = m.world.pairs.size();
  // A pair is skipped at a state only when its bound proves it beyond the margin and beyond
  // its group's closest distance so far (within the resolution), or the group's horizon
  // while nothing was measured within it: every pair at every state is then measured where
  // it could be its group's closest, or proven no closer. So the closest pair found is the
  // group's minimum over the states (to kClearanceResolution), or every pair of the group
  // is proven beyond the horizon.
  const auto floor = [&](int p) { return std::max(floor_margin, m.measure_below(m.GroupOf(p))); };

  // First state: every pair once, nearest bound first (so that the closest distances, which
  // cap the queries after them, drop early).
  m.Poses(states[0].q, &m.X_W, &m.center_W);
  std::vector<int>& order = m.closest_order;
  order.resize(pair_count);
  for (size_t p = 0; p < pair_count; ++p) {
    order[p] = static_cast<int>(p);
    m.lower_bound[p] = m.CheapBound(m.world.pairs[p]);
    m.slack_scale[p] = 1;  // −1: close (see kMaxSlackScale)
  }
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return m.lower_bound[a] < m.lower_bound[b]; });
  for (const int p : order) {
    const double cap = floor(p) + kQuerySlack;
    const double cheap = m.lower_bound[p];
    if (cheap > cap) {
      ++result->skipped_by_bound;
      continue;
    }
    m.lower_bound[p] = m.MeasureAt(p, states[0].t, m.X_W, cap, margin, !std::isfinite(cap), true);
  }

  InterruptPoller poller(interrupt, 16);
  bool interrupted = false;
  for (size_t k = 1; k < states.size(); ++k) {
    if (!poller.Poll("collision check").ok()) {
      interrupted = true;
      break;
    }
    const CheckedState& s0 = states[k - 1];
    const CheckedState& s1 = states[k];
    const Joints qm = m.StateAt(0.5 * (s0.t + s1.t), s0.q, s0.t, s1.q, s1.t);
    const Joints length = Impl::PathLength(s0.q, qm, s1.q);
    bool posed = false;
    for (size_t p = 0; p < pair_count; ++p) {
      const auto& pair = m.world.pairs[p];
      const double displacement = Impl::Displacement(pair, length);
      const double previous = m.lower_bound[p];
      const double predicted = previous - displacement;
      const double skip_above = floor(static_cast<int>(p));
      if (predicted > skip_above && predicted > 0) {
        m.lower_bound[p] = predicted;
        ++result->skipped_by_bound;
        continue;
      }
      if (!posed) {
        m.Poses(s1.q, &m.X_W, &m.center_W);
        posed = true;
      }
      const double cheap = m.CheapBound(pair);
      if (cheap > skip_above && cheap > 0 && previous + cheap > displacement) {
        m.lower_bound[p] = std::max(predicted, cheap);
        ++result->skipped_by_bound;
        continue;
      }
      const double cap = skip_above + std::abs(m.slack_scale[p]) *
                                          std::max(kQuerySlack, kQuerySlackSteps * displacement);
      const double d = m.MeasureAt(static_cast<int>(p), s1.t, m.X_W, cap, margin, false, true);
      m.lower_bound[p] = d;
      // A pruned query proved only its cap: the pair may be far, and a larger cap costs
      // little where nothing is near, so the next one doubles it. A measured distance within
      // kCloseSteps steps of the floor marks the pair close for the rest of the call: there a
      // query costs with its cap, and the smallest cap is the cheapest.
      if (d >= cap) {
        if (m.slack_scale[p] > 0) m.slack_scale[p] = std::min(2 * m.slack_scale[p], kMaxSlackScale);
      } else if (d - skip_above < kCloseSteps * displacement) {
        m.slack_scale[p] = -1;
      }
      // A contact at either end is reported already; otherwise prove the interval.
      if (d > 0 && previous > 0 && previous + d <= displacement) {
        m.Subdivide(static_cast<int>(p), s0.t, s0.q, previous, s1.t, s1.q, d, qm);
      }
    }
  }

  // Each group's closest pair over the states, and a contact between them if one was found.
  for (const MotionCheckResult::Finding& f : result->findings) {
    if (f.contact.distance > 0) continue;
    // The pair's group, as Pair::self says it: both bodies move with the robot.
    const int g = m.world.bodies[static_cast<size_t>(f.contact.body_a)].moving &&
                          m.world.bodies[static_cast<size_t>(f.contact.body_b)].moving
                      ? 1
                      : 0;
    if (m.groups[g].closest.distance > 0) m.groups[g].closest = f.contact;
  }
  ClearanceMinimum* out[2] = {&result->clearance, &result->self_clearance};
  for (int g = 0; g < 2; ++g) {
    const Impl::Group& group = m.groups[g];
    ClearanceMinimum& c = *out[g];
    c.closest = group.closest;
    if (group.closest.distance < result->closest.distance) result->closest = group.closest;
    if (interrupted) continue;
    if (group.closest.distance <= 0) {
      c.exact = true;
      c.at_least = 0;
    } else if (group.closest.distance < group.horizon) {
      c.exact = true;
      c.at_least = ClearanceLowerBound(group.closest.distance);
    } else {
      c.at_least = std::max(floor_margin, group.horizon);
    }
    c.at_least = std::min(c.at_least, group.closest.distance);
  }
}

}  // namespace cellpath::core
