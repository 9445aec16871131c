// The cells/violations fixture: one toolpath per event kind, each checked against its
// expected verdict in cells/violations/expected/<name>.json (the source of truth; format in
// cells/violations/README.md). The pipeline is the one of `cellpath validate`.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include "core/cell/cell.h"
#include "core/motion/planner.h"
#include "core/motion/sampler.h"
#include "core/robot/ik_solver.h"
#include "core/scene/collision_world.h"
#include "core/toolpath/pose_csv.h"
#include "core/validate/validation.h"

namespace cellpath::core {
namespace {

const std::string kCellDir = std::string(CELLPATH_SOURCE_DIR) + "/cells/violations";

// A minimal JSON value and parser: enough for the expected files (objects, arrays, strings
// without escapes beyond \" and \\, numbers, true/false/null).
struct Json {
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject } type = Type::kNull;
  bool boolean = false;
  double number = 0;
  std::string string;
  std::vector<Json> array;
  std::map<std::string, Json> object;

  bool Has(const std::string& key) const { return object.count(key) > 0; }
  const Json& operator[](const std::string& key) const { return object.at(key); }
};

class JsonParser {
 public:
  explicit JsonParser(std::string text) : s_(std::move(text)) {}

  bool Parse(Json* out) {
    if (!Value(out)) return false;
    Skip();
    return i_ == s_.size();
  }

 private:
  void Skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool Literal(const char* word) {
    const std::string w = word;
    if (s_.compare(i_, w.size(), w) != 0) return false;
    i_ += w.size();
    return true;
  }
  bool String(std::string* out) {
    if (s_[i_] != '"') return false;
    for (++i_; i_ < s_.size(); ++i_) {
      if (s_[i_] == '"') {
        ++i_;
        return true;
      }
      if (s_[i_] == '\\' && i_ + 1 < s_.size()) ++i_;
      *out += s_[i_];
    }
    return false;
  }
  bool Value(Json* v) {
    Skip();
    if (i_ >= s_.size()) return false;
    const char c = s_[i_];
    if (c == '{') {
      v->type = Json::Type::kObject;
      ++i_;
      Skip();
      if (s_[i_] == '}') return ++i_, true;
      while (true) {
        Skip();
        std::string key;
        if (!String(&key)) return false;
        Skip();
        if (s_[i_++] != ':') return false;
        if (!Value(&v->object[key])) return false;
        Skip();
        if (s_[i_] == ',') {
          ++i_;
          continue;
        }
        return s_[i_++] == '}';
      }
    }
    if (c == '[') {
      v->type = Json::Type::kArray;
      ++i_;
      Skip();
      if (s_[i_] == ']') return ++i_, true;
      while (true) {
        v->array.emplace_back();
        if (!Value(&v->array.back())) return false;
        Skip();
        if (s_[i_] == ',') {
          ++i_;
          continue;
        }
        return s_[i_++] == ']';
      }
    }
    if (c == '"') {
      v->type = Json::Type::kString;
      return String(&v->string);
    }
    if (Literal("true")) return v->type = Json::Type::kBool, v->boolean = true, true;
    if (Literal("false")) return v->type = Json::Type::kBool, true;
    if (Literal("null")) return true;
    size_t used = 0;
    try {
      v->number = std::stod(s_.substr(i_), &used);
    } catch (...) {
      return false;
    }
    v->type = Json::Type::kNumber;
    i_ += used;
    return true;
  }

  std::string s_;
  size_t i_ = 0;
};

Json LoadExpected(const std::string& name) {
  const std::string path = kCellDir + "/expected/" + name + ".json";
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  Json json;
  EXPECT_TRUE(in.good() || in.eof()) << path;
  EXPECT_TRUE(JsonParser(text.str()).Parse(&json)) << "cannot parse " << path;
  return json;
}

// The cell, its IK solver and its collision world, shared by every case.
struct Fixture {
  Cell cell;
  std::unique_ptr<IkSolver> ik;
  SceneDescription scene;
  std::unique_ptr<CollisionWorld> world;
  std::string error;
};

const Fixture& GetFixture() {
  static const Fixture* fixture = [] {
    auto* f = new Fixture;
    absl::StatusOr<Cell> cell = LoadCell(kCellDir);
    if (!cell.ok()) {
      f->error = std::string(cell.status().message());
      return f;
    }
    f->cell = std::move(*cell);
    f->ik = MakeIkSolver(f->cell.robot);
    absl::StatusOr<SceneDescription> scene = BuildScene(f->cell);
    if (!scene.ok()) {
      f->error = std::string(scene.status().message());
      return f;
    }
    f->scene = std::move(*scene);
    absl::StatusOr<std::unique_ptr<CollisionWorld>> world =
        CollisionWorld::Create(f->cell.robot, f->scene);
    if (!world.ok()) {
      f->error = std::string(world.status().message());
      return f;
    }
    f->world = std::move(*world);
    return f;
  }();
  return *fixture;
}

struct CaseRun {
  Toolpath toolpath;
  MotionPlan plan;
  std::vector<JointSample> samples;
  ValidationReport report;
};

// `cellpath validate` (client/job.cc, client/validate_command.cc) without the CLI.
void PlanAndValidate(const Fixture& f, const std::string& name, CaseRun* run,
                     int threads = ValidationOptions{}.threads) {
  absl::StatusOr<Toolpath> toolpath = ReadPoseCsv(kCellDir + "/toolpaths/" + name + ".csv");
  ASSERT_TRUE(toolpath.ok()) << toolpath.status();
  run->toolpath = std::move(*toolpath);
  MotionOptions options = f.cell.motion;
  if (run->toolpath.feed) options.feed = *run->toolpath.feed;
  if (run->toolpath.tolerance) options.tolerance = *run->toolpath.tolerance;
  if (run->toolpath.angular_tolerance) options.angular_tolerance = *run->toolpath.angular_tolerance;
  if (run->toolpath.as_programmed) options.as_programmed = *run->toolpath.as_programmed;
  PlanContext context;
  context.robot = &f.cell.robot;
  context.ik = f.ik.get();
  context.X_FT = f.cell.tool.X_FT;
  absl::StatusOr<MotionPlan> plan = PlanToolpath(context, run->toolpath, options);
  ASSERT_TRUE(plan.ok()) << plan.status();
  run->plan = std::move(*plan);
  absl::StatusOr<std::vector<JointSample>> samples = SampleTrajectory(run->plan, options.period);
  ASSERT_TRUE(samples.ok()) << samples.status();
  run->samples = std::move(*samples);
  ValidationOptions validation = ToValidationOptions(f.cell.validation);
  validation.threads = threads;
  absl::StatusOr<ValidationReport> report =
      ValidateTrajectory(run->plan, &run->samples, f.world.get(), validation);
  ASSERT_TRUE(report.ok()) << report.status();
  run->report = std::move(*report);
}

bool SameBodies(const Event& e, const Json& bodies) {
  const std::string a = bodies.array.at(0).string, b = bodies.array.at(1).string;
  return (e.body_a == a && e.body_b == b) || (e.body_a == b && e.body_b == a);
}

// Whether event e fits the expected entry x (the fields x gives).
bool Matches(const Fixture& f, const Event& e, const Json& x) {
  if (x.Has("kind") && EventKindName(e.kind) != x["kind"].string) return false;
  if (x.Has("severity") &&
      (e.severity == Severity::kError ? "error" : "warning") != x["severity"].string) {
    return false;
  }
  if (x.Has("move") && e.move != static_cast<int>(x["move"].number)) return false;
  if (x.Has("line") && e.source_line != static_cast<int>(x["line"].number)) return false;
  if (x.Has("bodies") && !SameBodies(e, x["bodies"])) return false;
  if (x.Has("joint")) {
    if (e.joint < 0 || f.cell.robot.joints()[e.joint].name != x["joint"].string) return false;
  }
  // A tolerated artefact of a joint jump: one instant (a single sample) long.
  if (x.Has("at_jump") && x["at_jump"].boolean && !(e.t_end - e.t_start < 1e-9)) return false;
  return true;
}

std::string Describe(const Event& e) {
  return std::string(EventKindName(e.kind)) +
         (e.severity == Severity::kError ? " error" : " warning") + " at move " +
         std::to_string(e.move) + " line " + std::to_string(e.source_line) + ": " + e.message;
}

// Distance from p to triangle (a, b, c) [m] (Ericson, Real-Time Collision Detection 5.1.5).
double PointTriangleDistance(const Vector3& p, const Vector3& a, const Vector3& b,
                             const Vector3& c) {
  const Vector3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Vector3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Vector3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  }
  const double denominator = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * denominator) + ac * (vc * denominator))).norm();
}

// Distance from the world point p_W to the surface of `body` posed at q [m], by brute force
// over its triangles (no FCL).
double DistanceToBody(const Fixture& f, const BodyDescription& body, const Joints& q,
                      const Vector3& p_W) {
  Isometry3 X_WB = body.X_FB;
  if (body.frame == kBaseFrame) X_WB = f.scene.X_WB * body.X_FB;
  if (body.frame >= 0) {
    std::array<Isometry3, kDof> X_Bj;
    f.cell.robot.JointFrames(q, &X_Bj);
    X_WB = f.scene.X_WB * X_Bj[static_cast<size_t>(body.frame)] * body.X_FB;
  }
  const Vector3 p = X_WB.inverse() * p_W;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : body.mesh.triangles) {
    best =
        std::min(best, PointTriangleDistance(p, body.mesh.vertices[t[0]], body.mesh.vertices[t[1]],
                                             body.mesh.vertices[t[2]]));
  }
  return best;
}

// The witness points of every collision and clearance event are in the world frame: each
// lies on its own body (a static body at its placement, a moving one at some state of the
// planned motion within the event's span, both by brute force over the body's triangles;
// the OctoMap environment is not a mesh and is left out), and a clearance's two points are
// its distance apart. Returns how many events were checked.
int CheckWitnesses(const Fixture& f, const CaseRun& run, const std::string& name) {
  int checked = 0;
  for (const Event& e : run.report.events) {
    if (e.kind != EventKind::kCollision && e.kind != EventKind::kClearance) continue;
    ++checked;
    const std::string what = name + ": " + Describe(e);
    if (e.kind == EventKind::kClearance) {
      EXPECT_NEAR((e.p_a - e.p_b).norm(), e.value, 1e-6) << what;
    }
    for (const auto& [body_name, p_W] : {std::pair{e.body_a, e.p_a}, std::pair{e.body_b, e.p_b}}) {
      const BodyDescription* body = nullptr;
      for (const BodyDescription& b : f.scene.bodies) {
        if (b.name == body_name) body = &b;
      }
      if (body_name == "environment") continue;
      if (body == nullptr) {
        ADD_FAILURE() << what << ": no body " << body_name;
        continue;
      }
      double distance = std::numeric_limits<double>::infinity();
      if (body->frame == kWorldFrame || body->frame == kBaseFrame) {
        distance = DistanceToBody(f, *body, Joints::Zero(), p_W);
      } else {
        // The finding lies between the event's first sample and the sample after its last.
        const double t0 = e.t_start, t1 = e.t_end + 2 * f.cell.motion.period;
        Joints q = run.samples.front().joints.q;
        for (const JointSample& s : run.samples) {
          if (s.t <= t0) q = s.joints.q;
        }
        for (int k = 0; k <= 400; ++k) {
          const double t = std::min(t0 + (t1 - t0) * k / 400, run.plan.duration());
          if (!PlannedJointsAt(run.plan, t, q, &q)) continue;
          distance = std::min(distance, DistanceToBody(f, *body, q, p_W));
        }
      }
      // Static bodies exactly; a moving one within what it moves in 1/400 of the span.
      const double allowed = body->frame < 0 ? 1e-6 : 5e-4;
      EXPECT_LT(distance, allowed)
          << what << ": the witness on " << body_name << " at (" << p_W.transpose() * 1e3
          << ") mm is " << distance * 1e3 << " mm off it";
    }
  }
  return checked;
}

class ViolationsTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ViolationsTest, MatchesExpected) {
  const Fixture& f = GetFixture();
  ASSERT_TRUE(f.error.empty()) << f.error;
  const std::string name = GetParam();
  const Json expected = LoadExpected(name);
  ASSERT_EQ(expected.type, Json::Type::kObject);
  CaseRun run;
  ASSERT_NO_FATAL_FAILURE(PlanAndValidate(f, name, &run));
  const ValidationReport& r = run.report;
  std::string all;
  for (const Event& e : r.events) all += "  " + Describe(e) + "\n";

  EXPECT_EQ(r.summary.pass ? "pass" : "fail", expected["verdict"].string) << all;
  // Every expected event is there.
  for (const Json& x : expected["events"].array) {
    bool found = false;
    for (const Event& e : r.events) found = found || Matches(f, e, x);
    EXPECT_TRUE(found) << name << ": expected " << x["kind"].string << " " << x["severity"].string
                       << " at move " << x["move"].number << " not reported; events:\n"
                       << all;
  }
  // No error event that is not expected (or tolerated).
  for (const Event& e : r.events) {
    if (e.severity != Severity::kError) continue;
    bool known = false;
    for (const Json& x : expected["events"].array) known = known || Matches(f, e, x);
    if (expected.Has("tolerated")) {
      for (const Json& x : expected["tolerated"].array) known = known || Matches(f, e, x);
    }
    EXPECT_TRUE(known) << name << ": unexpected " << Describe(e);
  }
  if (expected.Has("absent")) {
    for (const Json& x : expected["absent"].array) {
      for (const Event& e : r.events) {
        EXPECT_FALSE(Matches(f, e, x)) << name << ": must not report " << Describe(e);
      }
    }
  }
  const int witnessed = CheckWitnesses(f, run, name);
  if (name.find("hits") != std::string::npos || name == "self_collision") {
    EXPECT_GT(witnessed, 0) << name << ": no collision event to check";
  }
  if (expected.Has("min_clearance_mm")) {
    const double lo = expected["min_clearance_mm"].array.at(0).number;
    const double hi = expected["min_clearance_mm"].array.at(1).number;
    const double mm = r.summary.min_clearance * 1e3;
    EXPECT_GE(mm, lo);
    EXPECT_LE(mm, hi);
    std::printf("%s: min clearance %.3f mm (%s - %s)\n", name.c_str(), mm,
                r.summary.clearance_body_a.c_str(), r.summary.clearance_body_b.c_str());
    // The exact smallest distance at the samples (the summary's figure is exact only within
    // the margin; beyond it the engine may report a bound).
    CollisionChecker checker(*f.world);
    std::vector<Contact> contacts;
    double exact = std::numeric_limits<double>::infinity();
    for (const JointSample& s : run.samples) {
      checker.CheckState(s.joints.q, 0.05, &contacts);
      for (const Contact& c : contacts) exact = std::min(exact, c.distance);
    }
    EXPECT_GE(exact * 1e3, lo);
    EXPECT_LE(exact * 1e3, hi);
    std::printf("%s: exact min clearance at the samples %.3f mm\n", name.c_str(), exact * 1e3);
    if (expected.Has("min_clearance_bodies")) {
      Event e;
      e.body_a = r.summary.clearance_body_a;
      e.body_b = r.summary.clearance_body_b;
      EXPECT_TRUE(SameBodies(e, expected["min_clearance_bodies"])) << e.body_a << " - " << e.body_b;
    }
  }
  if (expected.Has("samples_clear") && expected["samples_clear"].boolean) {
    // Every sample alone is clear: only the motion check between samples sees the contact.
    CollisionChecker checker(*f.world);
    std::vector<Contact> contacts;
    for (const JointSample& s : run.samples) {
      checker.CheckState(s.joints.q, 0.0, &contacts);
      EXPECT_TRUE(contacts.empty()) << name << ": sample at t " << s.t << " s touches";
    }
    // Where the contact lies between its two samples, and how long it lasts there.
    const Event* hit = nullptr;
    for (const Event& e : r.events) {
      if (e.kind == EventKind::kCollision && hit == nullptr) hit = &e;
    }
    ASSERT_NE(hit, nullptr);
    size_t k = 0;
    while (k + 1 < run.samples.size() && run.samples[k + 1].t <= hit->t_start) ++k;
    ASSERT_LT(k + 1, run.samples.size());
    const JointSample& s0 = run.samples[k];
    const JointSample& s1 = run.samples[k + 1];
    const int steps = 4000;
    double first = -1, last = -1;
    for (int i = 1; i < steps; ++i) {
      const double t = s0.t + (s1.t - s0.t) * i / steps;
      Joints q;
      ASSERT_TRUE(PlannedJointsAt(run.plan, t, s0.joints.q, &q));
      checker.CheckState(q, 0.0, &contacts);
      if (!contacts.empty()) {
        if (first < 0) first = t;
        last = t;
      }
    }
    EXPECT_GT(first, s0.t) << "the motion between the samples must touch the plate";
    const double step_mm = (s1.p - s0.p).norm() * 1e3;
    std::printf(
        "%s: samples at %.3f and %.3f s (%.2f mm apart) both clear; contact from %.4f to "
        "%.4f s (%.2f ms)\n",
        name.c_str(), s0.t, s1.t, step_mm, first, last, (last - first) * 1e3);
  }
}

INSTANTIATE_TEST_SUITE_P(Cells, ViolationsTest,
                         ::testing::Values("self_collision", "holder_hits_workpiece",
                                           "link_hits_fixture", "link_hits_octomap", "thin_plate",
                                           "position_limit", "velocity_limit", "feed_held",
                                           "wrist_singularity", "unreachable",
                                           "configuration_change", "clean_tight_clearance"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

// The collision sweep's threads change nothing: every toolpath of the cell validated on 1,
// 2, 3 and 7 threads gives the same events, in the same order, to the bit, and the same
// summary. The pieces the threads share (kSweepPiece samples) are the same on any number.
TEST(ViolationsCell, ValidationIsTheSameOnAnyNumberOfThreads) {
  const Fixture& f = GetFixture();
  ASSERT_TRUE(f.error.empty()) << f.error;
  size_t longest = 0, events = 0;
  for (const CellToolpath& t : f.cell.toolpaths) {
    const std::string name = t.name;
    CaseRun one;
    PlanAndValidate(f, name, &one, 1);
    longest = std::max(longest, one.samples.size());
    events += one.report.events.size();
    for (const int threads : {2, 3, 7}) {
      CaseRun many;
      PlanAndValidate(f, name, &many, threads);
      SCOPED_TRACE(name + " on " + std::to_string(threads) + " threads");
      ASSERT_EQ(many.report.events.size(), one.report.events.size());
      for (size_t i = 0; i < one.report.events.size(); ++i) {
        const Event& a = one.report.events[i];
        const Event& b = many.report.events[i];
        EXPECT_EQ(a.kind, b.kind) << i;
        EXPECT_EQ(a.t_start, b.t_start) << i;
        EXPECT_EQ(a.t_end, b.t_end) << i;
        EXPECT_EQ(a.value, b.value) << i;
        EXPECT_EQ(a.body_a, b.body_a) << i;
        EXPECT_EQ(a.body_b, b.body_b) << i;
        EXPECT_EQ(a.p_a, b.p_a) << i;
        EXPECT_EQ(a.p_b, b.p_b) << i;
        EXPECT_EQ(a.message, b.message) << i;
      }
      const ValidationSummary& x = one.report.summary;
      const ValidationSummary& y = many.report.summary;
      EXPECT_EQ(x.pass, y.pass);
      EXPECT_EQ(x.errors, y.errors);
      EXPECT_EQ(x.warnings, y.warnings);
      EXPECT_EQ(x.min_clearance, y.min_clearance);
      EXPECT_EQ(x.clearance.distance, y.clearance.distance);
      EXPECT_EQ(x.clearance.exact, y.clearance.exact);
      EXPECT_EQ(x.clearance.at_least, y.clearance.at_least);
      EXPECT_EQ(x.self_clearance.at_least, y.self_clearance.at_least);
      EXPECT_EQ(x.exact_collision_queries, y.exact_collision_queries);
      EXPECT_EQ(x.subdivisions, y.subdivisions);
      ASSERT_EQ(one.samples.size(), many.samples.size());
      for (size_t k = 0; k < one.samples.size(); ++k) {
        ASSERT_EQ(one.samples[k].flags, many.samples[k].flags) << "sample " << k;
      }
    }
  }
  // Runs longer than a piece, so that the threads share them out.
  EXPECT_GT(longest, 2 * kSweepPiece);
  EXPECT_GT(events, 10u);
}

TEST(ViolationsCell, ValidationThreadsOutOfRangeAreRefused) {
  const Fixture& f = GetFixture();
  ASSERT_TRUE(f.error.empty()) << f.error;
  CaseRun run;
  PlanAndValidate(f, "thin_plate", &run);
  for (const int threads : {0, -1, kMaxValidationThreads + 1}) {
    ValidationOptions options = ToValidationOptions(f.cell.validation);
    options.threads = threads;
    absl::StatusOr<ValidationReport> report =
        ValidateTrajectory(run.plan, &run.samples, f.world.get(), options);
    ASSERT_FALSE(report.ok()) << threads;
    EXPECT_NE(std::string(report.status().message()).find("threads must be in [1, 16]"),
              std::string::npos)
        << report.status();
  }
}

// Every toolpath the cell lists has its expected file, and the test covers them all.
TEST(ViolationsCell, EveryToolpathHasAnExpectedVerdict) {
  const Fixture& f = GetFixture();
  ASSERT_TRUE(f.error.empty()) << f.error;
  EXPECT_EQ(f.cell.toolpaths.size(), 12u);
  for (const CellToolpath& t : f.cell.toolpaths) {
    std::ifstream in(kCellDir + "/expected/" + t.name + ".json");
    EXPECT_TRUE(in.good()) << t.name;
  }
}

}  // namespace
}  // namespace cellpath::core
