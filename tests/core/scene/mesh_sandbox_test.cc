// The mesh sandbox (core/scene/mesh_sandbox.h) with the real worker, cellpath-mesh-worker of
// this build: it parses what the in-process loader parses, bit for bit; a crash, the CPU and
// memory limits, the timeout, a deadline and a cancellation each end the worker with a clear
// status naming the mesh, and leave no child process behind; workers are capped; an answer
// that breaks the rules (from a fake worker) is refused.

#include "core/scene/mesh_sandbox.h"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/common/interrupt.h"
#include "core/scene/mesh.h"
#include "tests/core/scene/hostile_meshes.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kShadowMemory = true;  // no RLIMIT_AS in sanitizer builds
#else
constexpr bool kShadowMemory = false;
#endif

namespace cellpath::core {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::chrono::milliseconds kStopBound(2000 * CELLPATH_SLOWDOWN);

std::unique_ptr<MeshSandbox> MakeSandbox(MeshSandboxLimits limits = {}) {
  const std::string worker = DefaultMeshWorkerPath();
  EXPECT_FALSE(worker.empty()) << "cellpath-mesh-worker not built";
  absl::StatusOr<std::unique_ptr<MeshSandbox>> sandbox = MeshSandbox::Create(worker, limits);
  EXPECT_TRUE(sandbox.ok()) << sandbox.status();
  return sandbox.ok() ? std::move(*sandbox) : nullptr;
}

// No child process of this test is running or left unreaped.
::testing::AssertionResult NoChildren() {
  int status = 0;
  const pid_t pid = ::waitpid(-1, &status, WNOHANG);
  if (pid == -1 && errno == ECHILD) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "a child process is left: waitpid gave " << pid;
}

::testing::AssertionResult Fails(const absl::StatusOr<TriangleMesh>& result, absl::StatusCode code,
                                 const std::string& fragment) {
  if (result.ok()) return ::testing::AssertionFailure() << "loaded";
  if (result.status().code() != code ||
      result.status().message().find(fragment) == std::string::npos) {
    return ::testing::AssertionFailure() << "expected " << absl::StatusCodeToString(code)
                                         << " with '" << fragment << "', got " << result.status();
  }
  return ::testing::AssertionSuccess();
}

MeshLoadOptions In(const MeshSandbox& sandbox, const Interrupt* interrupt = nullptr) {
  MeshLoadOptions options;
  options.sandbox = &sandbox;
  options.interrupt = interrupt;
  return options;
}

void ExpectSame(const absl::StatusOr<TriangleMesh>& a, const absl::StatusOr<TriangleMesh>& b,
                const std::string& what) {
  ASSERT_EQ(a.ok(), b.ok()) << what << ": " << a.status() << " / " << b.status();
  if (!a.ok()) {
    EXPECT_EQ(a.status(), b.status()) << what;
    return;
  }
  EXPECT_EQ(a->source, b->source) << what;
  EXPECT_EQ(a->vertices, b->vertices) << what;  // exact: doubles go over the socket as bits
  EXPECT_EQ(a->triangles, b->triangles) << what;
}

std::vector<std::string> RepositoryMeshes() {
  std::vector<std::string> paths;
  for (const auto& entry :
       fs::recursive_directory_iterator(std::string(CELLPATH_SOURCE_DIR) + "/meshes")) {
    if (entry.is_regular_file() && entry.path().extension() == ".stl") {
      paths.push_back(entry.path().string());
    }
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

TEST(MeshSandboxTest, ParsesWhatTheInProcessLoaderParses) {
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox();
  ASSERT_NE(sandbox, nullptr);
  const std::vector<std::string> files = RepositoryMeshes();
  ASSERT_GT(files.size(), 10u);
  const std::int64_t started = sandbox->started_workers();
  MeshLoadOptions scaled = In(*sandbox);
  scaled.unit = 1e-3;
  scaled.scale = Vector3(1, -2, 0.5);  // a mirror: the winding is restored on both sides
  for (const std::string& path : files) {
    ExpectSame(LoadMesh(path, In(*sandbox)), LoadMesh(path), path);
    MeshLoadOptions here = scaled;
    here.sandbox = nullptr;
    ExpectSame(LoadMesh(path, scaled), LoadMesh(path, here), path + " scaled");
  }
  // One worker for each sandboxed load (options.sandbox: no session).
  EXPECT_EQ(sandbox->started_workers(), started + 2 * static_cast<std::int64_t>(files.size()));
  // Buffers of every format, and errors, come back the same too.
  const std::string nan_obj = "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n";
  const std::pair<std::string, std::string> buffers[] = {
      {"tri.ply", testing::AsciiPly()},
      {"tri_binary.ply", testing::BinaryPly()},
      {"fan.dae", testing::InstanceFanCollada(6)},
      {"nested.dae", testing::NestedCollada(100)},
      {"polygon.obj", testing::SlowObj(50)},
      {"random.stl", testing::RandomStl(500)},
      {"far.obj", testing::ObjWithIndex(1000000000)},
      {"zero.obj", testing::ObjWithIndex(0)},
      {"negative.obj", testing::ObjWithIndex(-5)},
      {"nan.obj", nan_obj},
  };
  for (const auto& [name, data] : buffers) {
    ExpectSame(LoadMeshFromMemory(data, name, In(*sandbox)), LoadMeshFromMemory(data, name), name);
  }
  EXPECT_TRUE(Fails(LoadMeshFromMemory(testing::ObjWithIndex(1000000000), "far.obj", In(*sandbox)),
                    absl::StatusCode::kInvalidArgument, "far.obj: cannot read the mesh"));
  EXPECT_EQ(sandbox->live_workers(), 0);
  EXPECT_TRUE(NoChildren());
}

TEST(MeshSandboxTest, ACrashIsAnInvalidArgumentNamingTheMesh) {
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox();
  ASSERT_NE(sandbox, nullptr);
  // 50,000 chained <instance_node>s pass the depth check (the XML nests 4 deep) and overflow
  // assimp's stack: in process, this would kill the caller.
  const std::string chain = testing::InstanceChainCollada(50000);
  EXPECT_TRUE(Fails(LoadMeshFromMemory(chain, "chain.dae", In(*sandbox)),
                    absl::StatusCode::kInvalidArgument,
                    "chain.dae: the mesh parser crashed (SIGSEGV; e.g. a file nested too deeply)"));
  EXPECT_EQ(sandbox->live_workers(), 0);
  EXPECT_TRUE(NoChildren());
  // The sandbox keeps working.
  EXPECT_TRUE(LoadMeshFromMemory(testing::AsciiPly(), "after.ply", In(*sandbox)).ok());
}

TEST(MeshSandboxTest, TheCpuLimitStopsASlowParse) {
  MeshSandboxLimits limits;
  limits.cpu_seconds = 1;
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox(limits);
  ASSERT_NE(sandbox, nullptr);
  // A 20,000-corner polygon: seconds of quadratic triangulation from 570 kB of OBJ.
  const absl::StatusOr<TriangleMesh> slow =
      LoadMeshFromMemory(testing::SlowObj(), "slow.obj", In(*sandbox));
  EXPECT_TRUE(Fails(slow, absl::StatusCode::kInvalidArgument,
                    "slow.obj: the mesh parser was stopped after "));
  EXPECT_TRUE(Fails(slow, absl::StatusCode::kInvalidArgument, " s of CPU (its limit)"));
  EXPECT_EQ(sandbox->live_workers(), 0);
  EXPECT_TRUE(NoChildren());
}

TEST(MeshSandboxTest, TheTimeoutStopsASlowParse) {
  MeshSandboxLimits limits;
  limits.timeout = std::chrono::milliseconds(300);
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox(limits);
  ASSERT_NE(sandbox, nullptr);
  const Clock::time_point start = Clock::now();
  EXPECT_TRUE(Fails(LoadMeshFromMemory(testing::SlowObj(), "slow.obj", In(*sandbox)),
                    absl::StatusCode::kInvalidArgument,
                    "slow.obj: the mesh parser was stopped after 0.3 s (its time limit)"));
  EXPECT_LT(Clock::now() - start, kStopBound);
  EXPECT_EQ(sandbox->live_workers(), 0);
  EXPECT_TRUE(NoChildren());
}

TEST(MeshSandboxTest, ADeadlineOrACancellationKillsTheWorker) {
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox();
  ASSERT_NE(sandbox, nullptr);
  const std::string slow = testing::SlowObj();
  {
    const Interrupt deadline(Clock::now() + std::chrono::milliseconds(100));
    const Clock::time_point start = Clock::now();
    EXPECT_TRUE(Fails(LoadMeshFromMemory(slow, "slow.obj", In(*sandbox, &deadline)),
                      absl::StatusCode::kDeadlineExceeded,
                      "slow.obj: the deadline passed before the mesh parse finished"));
    EXPECT_LT(Clock::now() - start, kStopBound);
    EXPECT_EQ(sandbox->live_workers(), 0);
    EXPECT_TRUE(NoChildren());
  }
  {
    std::atomic<bool> cancelled{false};
    const Interrupt cancel(Clock::time_point::max(), &cancelled);
    std::thread canceller([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(150));
      cancelled = true;
    });
    const Clock::time_point start = Clock::now();
    EXPECT_TRUE(Fails(LoadMeshFromMemory(slow, "slow.obj", In(*sandbox, &cancel)),
                      absl::StatusCode::kCancelled,
                      "slow.obj: the request was cancelled during the mesh parse"));
    canceller.join();
    EXPECT_LT(Clock::now() - start, kStopBound);
    EXPECT_EQ(sandbox->live_workers(), 0);
    EXPECT_TRUE(NoChildren());
  }
  // An interrupt that has fired before the load stops it before any process.
  const Interrupt past(Clock::now() - std::chrono::seconds(1));
  const std::int64_t started = sandbox->started_workers();
  EXPECT_TRUE(Fails(LoadMeshFromMemory(testing::AsciiPly(), "t.ply", In(*sandbox, &past)),
                    absl::StatusCode::kDeadlineExceeded, "t.ply: the deadline passed"));
  EXPECT_EQ(sandbox->started_workers(), started);
}

TEST(MeshSandboxTest, TheMemoryLimitStopsAGreedyParse) {
  if (kShadowMemory) GTEST_SKIP() << "sanitizer builds set no RLIMIT_AS";
  MeshSandboxLimits limits;
  limits.address_space_bytes = std::uint64_t{256} << 20;
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox(limits);
  ASSERT_NE(sandbox, nullptr);
  // 200,000 unconnected facets (10 MB): assimp peaks at 430 MB resident on them.
  const std::string big = testing::RandomStl(200000);
  const absl::StatusOr<TriangleMesh> result = LoadMeshFromMemory(big, "big.stl", In(*sandbox));
  EXPECT_TRUE(Fails(result, absl::StatusCode::kInvalidArgument, "big.stl: ")) << result.status();
  EXPECT_TRUE(Fails(result, absl::StatusCode::kInvalidArgument, "memory")) << result.status();
  EXPECT_EQ(sandbox->live_workers(), 0);
  EXPECT_TRUE(NoChildren());
}

TEST(MeshSandboxTest, WorkersAreCappedAndWaitingForOneHonoursTheInterrupt) {
  MeshSandboxLimits limits;
  limits.max_workers = 2;
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox(limits);
  ASSERT_NE(sandbox, nullptr);
  // 8 threads loading at once never have more than 2 workers alive.
  std::atomic<bool> done{false};
  std::atomic<int> most{0};
  std::thread monitor([&] {
    while (!done) {
      most = std::max(most.load(), sandbox->live_workers());
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  std::vector<std::thread> loaders;
  std::atomic<int> loaded{0};
  for (int t = 0; t < 8; ++t) {
    loaders.emplace_back([&, t] {
      for (int i = 0; i < 3; ++i) {
        if (LoadMeshFromMemory(testing::SlowObj(300 + t), "p.obj", In(*sandbox)).ok()) ++loaded;
      }
    });
  }
  for (std::thread& t : loaders) t.join();
  done = true;
  monitor.join();
  EXPECT_EQ(loaded.load(), 24);
  EXPECT_GE(most.load(), 1);
  EXPECT_LE(most.load(), 2);

  // Two sessions hold both slots (a session keeps its worker): a third load waits, and gives
  // up at its deadline without starting a process.
  MeshSandbox::Session first(*sandbox), second(*sandbox);
  ASSERT_TRUE(first.LoadMeshFromMemory(testing::AsciiPly(), "a.ply").ok());
  ASSERT_TRUE(second.LoadMeshFromMemory(testing::AsciiPly(), "b.ply").ok());
  EXPECT_EQ(sandbox->live_workers(), 2);
  const std::int64_t started = sandbox->started_workers();
  const Interrupt deadline(Clock::now() + std::chrono::milliseconds(200));
  const Clock::time_point start = Clock::now();
  EXPECT_TRUE(Fails(LoadMeshFromMemory(testing::AsciiPly(), "c.ply", In(*sandbox, &deadline)),
                    absl::StatusCode::kDeadlineExceeded,
                    "c.ply: the deadline passed before the wait for a mesh parser finished"));
  EXPECT_LT(Clock::now() - start, kStopBound);
  EXPECT_EQ(sandbox->started_workers(), started);
}

TEST(MeshSandboxTest, ASessionParsesManyMeshesInOneWorker) {
  std::unique_ptr<MeshSandbox> sandbox = MakeSandbox();
  ASSERT_NE(sandbox, nullptr);
  const std::int64_t before = sandbox->started_workers();
  {
    MeshSandbox::Session session(*sandbox);
    const std::vector<std::string> meshes = RepositoryMeshes();
    for (const std::string& path : meshes) {
      ExpectSame(session.LoadMesh(path), LoadMesh(path), path);
    }
    // One worker for all in a Release build; a sanitizer build's slower worker is replaced
    // whenever it has used a second of CPU, still far fewer than one per mesh.
    EXPECT_GE(sandbox->started_workers(), before + 1);
    EXPECT_LT(sandbox->started_workers() - before, static_cast<std::int64_t>(meshes.size()) / 2);
  }
  EXPECT_EQ(sandbox->live_workers(), 0);
  {
    // A fresh session, so that the worker is far from its second of CPU (the session above may
    // have used most of it on a loaded machine): a clean error keeps the worker; a crash costs
    // it, and the next load starts another.
    MeshSandbox::Session session(*sandbox);
    EXPECT_FALSE(session.LoadMeshFromMemory(testing::ObjWithIndex(0), "zero.obj").ok());
    const std::int64_t kept = sandbox->started_workers();
    EXPECT_EQ(sandbox->live_workers(), 1);
    EXPECT_TRUE(session.LoadMeshFromMemory(testing::AsciiPly(), "kept.ply").ok());
    EXPECT_EQ(sandbox->started_workers(), kept);
    EXPECT_TRUE(Fails(session.LoadMeshFromMemory(testing::InstanceChainCollada(50000), "chain.dae"),
                      absl::StatusCode::kInvalidArgument, "chain.dae: the mesh parser crashed"));
    EXPECT_EQ(sandbox->live_workers(), 0);
    const std::int64_t crashed = sandbox->started_workers();
    EXPECT_TRUE(session.LoadMeshFromMemory(testing::AsciiPly(), "after.ply").ok());
    EXPECT_EQ(sandbox->started_workers(), crashed + 1);
    EXPECT_EQ(sandbox->live_workers(), 1);
  }
  EXPECT_EQ(sandbox->live_workers(), 0);
  EXPECT_TRUE(NoChildren());
}

// ---------------------------------------------------------------------------------------------
// Workers that are not, or that answer wrongly (a worker compromised by its file).

std::string Octal(const std::string& bytes) {
  std::string out;
  char escape[8];
  for (unsigned char c : bytes) {
    std::snprintf(escape, sizeof(escape), "\\%03o", c);
    out += escape;
  }
  return out;
}

template <typename T>
std::string Bytes(const T& value) {
  return std::string(reinterpret_cast<const char*>(&value), sizeof(value));
}

// An answer of the protocol: a mesh with these counts, coordinates and corners.
std::string MeshAnswer(std::uint64_t vertices, std::uint64_t triangles,
                       const std::vector<double>& coordinates, const std::vector<int>& corners) {
  std::string s = std::string("MESA") + Bytes(std::uint32_t{1}) + Bytes(std::int32_t{0}) +
                  Bytes(std::uint32_t{0}) + Bytes(vertices) + Bytes(triangles);
  for (double c : coordinates) s += Bytes(c);
  for (int c : corners) s += Bytes(std::int32_t{c});
  return s;
}

// An error answer: status `code`, a message length, the message.
std::string ErrorAnswer(std::int32_t code, std::uint32_t length, const std::string& message) {
  return std::string("MESA") + Bytes(std::uint32_t{0}) + Bytes(code) + Bytes(length) +
         Bytes(std::uint64_t{0}) + Bytes(std::uint64_t{0}) + message;
}

class FakeWorkerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("fake_worker_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A worker script that says hello, writes `answer` and sleeps, or exits (it reads nothing).
  std::string Script(const std::string& answer, bool exit = false) {
    const std::string path = (dir_ / (std::string("w") + std::to_string(count_++))).string();
    std::ofstream(path) << "#!/bin/sh\nprintf '"
                        << Octal(std::string("HELO") + Bytes(std::uint32_t{1})) << "' >&3\nprintf '"
                        << Octal(answer) << "' >&3\n"
                        << (exit ? "exit 0\n" : "exec sleep 30\n");
    ::chmod(path.c_str(), 0755);
    return path;
  }

  fs::path dir_;
  int count_ = 0;
};

TEST_F(FakeWorkerTest, AWorkerThatIsNoneIsRefused) {
  EXPECT_EQ(MeshSandbox::Create("/nonexistent/worker").status().code(),
            absl::StatusCode::kNotFound);
  const absl::StatusOr<std::unique_ptr<MeshSandbox>> not_a_worker =
      MeshSandbox::Create("/bin/true");
  EXPECT_EQ(not_a_worker.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(not_a_worker.status().message().find("does not work"), std::string::npos)
      << not_a_worker.status();
  MeshSandboxLimits bad;
  bad.max_workers = 0;
  EXPECT_EQ(MeshSandbox::Create(DefaultMeshWorkerPath(), bad).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(NoChildren());
}

TEST_F(FakeWorkerTest, AnswersThatBreakTheRulesAreRefusedAndTheWorkerKilled) {
  const std::vector<double> triangle = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::vector<double> with_nan = {0, 0, 0, std::nan(""), 0, 0, 0, 1, 0};
  struct Case {
    std::string answer;
    std::string fragment;
    bool exit = false;
  };
  const Case cases[] = {
      {MeshAnswer(3, 1, triangle, {0, 1, 7}),
       "m.obj: the mesh parser's answer is invalid: triangle 0 names vertex 7 of 3"},
      {MeshAnswer(3, 1, triangle, {0, -1, 2}), "triangle 0 names vertex -1 of 3"},
      {MeshAnswer(3, 1, with_nan, {0, 1, 2}),
       "the mesh parser's answer is invalid: vertex 1 is "
       "not finite"},
      {MeshAnswer(3, 20000000, triangle, {}),
       "m.obj: the mesh has 20000000 triangles, more than the 10000000 allowed"},
      {MeshAnswer(std::uint64_t{1} << 40, 1, {}, {}), "the mesh has 1099511627776 vertices"},
      {MeshAnswer(3, 1, triangle, {0, 1}),  // cut off, and gone
       "m.obj: the mesh parser exited with status 0 before answering", true},
      {MeshAnswer(3, 1, triangle, {0, 1}),  // cut off, and stalled
       "m.obj: the mesh parser was stopped after 2 s (its time limit)"},
      {ErrorAnswer(3, std::uint32_t{1} << 30, ""),
       "the mesh parser's answer is invalid: its message has 1073741824 bytes"},
      {ErrorAnswer(13, 2, "ok"), "the mesh parser's answer is invalid: its status code is 13"},
      {ErrorAnswer(3, 13, "m.obj: \x01\xff bad"), "m.obj: ?? bad"},  // printable only
      {std::string("XXXX") + std::string(28, '\0'),
       "the mesh parser's answer is invalid: its framing"},
  };
  for (const Case& c : cases) {
    MeshSandboxLimits limits;
    limits.timeout = std::chrono::milliseconds(2000);
    absl::StatusOr<std::unique_ptr<MeshSandbox>> sandbox =
        MeshSandbox::Create(Script(c.answer, c.exit), limits);
    ASSERT_TRUE(sandbox.ok()) << sandbox.status();
    const absl::StatusOr<TriangleMesh> result =
        LoadMeshFromMemory(testing::ObjWithIndex(3), "m.obj", In(**sandbox));
    EXPECT_TRUE(Fails(result, absl::StatusCode::kInvalidArgument, c.fragment));
    EXPECT_EQ((*sandbox)->live_workers(), 0);
    EXPECT_TRUE(NoChildren());
  }
  // A well-formed answer from the fake is taken as it is: the triangle, named by the caller.
  absl::StatusOr<std::unique_ptr<MeshSandbox>> sandbox =
      MeshSandbox::Create(Script(MeshAnswer(3, 1, triangle, {0, 1, 2})));
  ASSERT_TRUE(sandbox.ok());
  const absl::StatusOr<TriangleMesh> mesh =
      LoadMeshFromMemory(testing::ObjWithIndex(3), "m.obj", In(**sandbox));
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->source, "m.obj");
  EXPECT_EQ(mesh->triangles.size(), 1u);
}

}  // namespace
}  // namespace cellpath::core
