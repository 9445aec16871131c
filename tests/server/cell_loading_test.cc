// How the server's cell cache loads cells, on a real server: a load never holds a caller's
// thread nor a listing, a waiting caller stops at its deadline, a failed load is kept until a
// file it read changes, a load beyond the load budget fails, and loaded cells stay within
// the cache's memory budget, least recently used unloaded first; a broken cell of each kind
// that once hung its load is a quick error naming what is wrong.

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "tests/server/server_fixture.h"

namespace cellpath::server {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using testing::ReadFile;
using testing::TempFolder;
using testing::TestServer;
using testing::WriteFile;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

grpc::Status GetCell(TestServer& server, const std::string& id, double deadline_s = 600) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<int>(deadline_s * 1000)));
  v1::GetCellRequest request;
  request.set_cell_id(id);
  v1::GetCellResponse response;
  return server.cells().GetCell(&context, request, &response);
}

const v1::CellSummary* Find(const v1::ListCellsResponse& list, const std::string& id) {
  for (const v1::CellSummary& c : list.cells()) {
    if (c.cell_id() == id) return &c;
  }
  return nullptr;
}

v1::ListCellsResponse List(TestServer& server, grpc::Status* status, double deadline_s = 5) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::milliseconds(static_cast<int>(deadline_s * 1000)));
  v1::ListCellsResponse response;
  *status = server.cells().ListCells(&context, v1::ListCellsRequest(), &response);
  return response;
}

TEST(CellLoadingTest, AListingNeverWaitsForALoadAndAWaitingCallerStopsAtItsDeadline) {
  TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  testing::AddSheetCell(root, "sheet", 700);  // ~1 M triangles
  TestServer server(root);
  grpc::Status listed;
  v1::ListCellsResponse before = List(server, &listed);
  ASSERT_TRUE(listed.ok()) << listed.error_message();
  ASSERT_NE(Find(before, "sheet"), nullptr);
  EXPECT_EQ(Find(before, "sheet")->load_state(), v1::CELL_LOAD_STATE_NOT_LOADED);
  EXPECT_EQ(Find(before, "sheet")->name(), "paper");
  EXPECT_EQ(Find(before, "sheet")->robot_name(), Find(before, "paper")->robot_name());
  EXPECT_FALSE(Find(before, "sheet")->robot_name().empty());
  EXPECT_EQ(server.server().cells().load_count(), 0);  // listing loads nothing

  // A caller with a short deadline gives up waiting; the load goes on for the next one.
  const Clock::time_point start = Clock::now();
  const grpc::Status impatient = GetCell(server, "sheet", 0.2);
  EXPECT_EQ(impatient.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
      << impatient.error_message();
  EXPECT_LT(SecondsSince(start), 0.2 + 0.5 * CELLPATH_SLOWDOWN);
  // So does a PlanToolpath: gRPC frees its request long before the load ends, and nothing
  // reads it then (the ASan build checks).
  const testing::PlanResult gave_up =
      testing::Plan(server.trajectories(), testing::CellToolpathRequest("sheet", "table1"),
                    std::chrono::milliseconds(200));
  EXPECT_EQ(gave_up.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
      << gave_up.status.error_message();
  // Neither waits on the server any more: calls that gave up hold nothing while a load lasts.
  const Clock::time_point given_up = Clock::now();
  while ((server.server().cells().waiting() != 0 || server.server().active_calls() != 0) &&
         SecondsSince(given_up) < 2) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(server.server().cells().waiting(), 0);
  EXPECT_EQ(server.server().active_calls(), 0);
  grpc::Status patient;
  std::thread waiter([&] { patient = GetCell(server, "sheet"); });
  // Meanwhile listings answer at once, and other cells load and serve.
  const Clock::time_point list_start = Clock::now();
  v1::ListCellsResponse during = List(server, &listed, 1.0);
  ASSERT_TRUE(listed.ok()) << listed.error_message();
  EXPECT_LT(SecondsSince(list_start), 0.5 * CELLPATH_SLOWDOWN);
  EXPECT_EQ(Find(during, "sheet")->load_state(), v1::CELL_LOAD_STATE_LOADING);
  EXPECT_TRUE(GetCell(server, "paper").ok());
  waiter.join();
  EXPECT_TRUE(patient.ok()) << patient.error_message();
  EXPECT_EQ(server.server().cells().load_count(), 2);  // one load of the sheet for both
  v1::ListCellsResponse after = List(server, &listed);
  EXPECT_EQ(Find(after, "sheet")->load_state(), v1::CELL_LOAD_STATE_LOADED);
}

// A copy of cells/paper named `id` whose URDF has `edit` applied.
void AddUrdfCell(const std::string& root, const std::string& id,
                 const std::function<void(std::string*)>& edit) {
  const fs::path folder = fs::path(root) / id;
  fs::copy(fs::path(root) / "paper", folder, fs::copy_options::recursive);
  const fs::path urdf = folder / "robot" / "kr6_r900.urdf";
  std::string text = ReadFile(urdf);
  edit(&text);
  WriteFile(urdf, text);
}

// Puts `collision` in link_2, before its own.
std::function<void(std::string*)> Link2Collision(const std::string& geometry) {
  return [geometry](std::string* urdf) {
    const std::string link = "<link name=\"link_2\">";
    urdf->replace(urdf->find(link), link.size(),
                  link + "<collision><geometry>" + geometry + "</geometry></collision>");
  };
}

// The cells whose load once grew memory without end (a joint cycle), built collision
// objects of 1e308 m or NaN, or dropped a link's collision body, on a real server: each is
// an INVALID_ARGUMENT naming the joint or link, at once and on every later request; a
// listing answers at once with each FAILED and its error; the good cell is served within a
// second after each, and health stays SERVING.
TEST(CellLoadingTest, EachBrokenCellIsAQuickErrorNamingItAndTheServerKeepsServing) {
  TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  struct Case {
    std::string id, fragment;
  };
  const std::vector<Case> cases = {
      {"cycle", "joint 'loop_b' closes a cycle of links"},
      {"two_parents", "link 'link_3' is the child of two joints"},
      {"deep", "nested 65 elements deep"},
      {"scale", "link 'link_2'"},
      {"cylinder", "link 'link_2'"},
      {"nan_box", "link 'link_2'"},
      {"bogus", "link 'link_2' <collision> #1 has an unknown geometry <bogus>"},
      {"empty", "link 'link_2' <collision> #1 has an empty <geometry>"},
  };
  AddUrdfCell(root, "cycle", [](std::string* urdf) {
    // Two links off the chain, each the other's parent: urdfdom still finds one root.
    urdf->insert(urdf->rfind("</robot>"),
                 R"(<link name="loop_1"/><link name="loop_2"/>
  <joint name="loop_a" type="fixed"><parent link="loop_1"/><child link="loop_2"/></joint>
  <joint name="loop_b" type="fixed"><parent link="loop_2"/><child link="loop_1"/></joint>
)");
  });
  AddUrdfCell(root, "two_parents", [](std::string* urdf) {
    urdf->insert(
        urdf->rfind("</robot>"),
        R"(<joint name="again" type="fixed"><parent link="base_link"/><child link="link_3"/></joint>
)");
  });
  AddUrdfCell(root, "deep", [](std::string* urdf) {
    std::string deep;
    for (int i = 0; i < 300; ++i) deep += "<a>";
    for (int i = 0; i < 300; ++i) deep += "</a>";
    urdf->insert(urdf->rfind("</robot>"), deep);
  });
  AddUrdfCell(root, "scale",
              Link2Collision(R"(<mesh filename="package://cellpath_meshes/kr6_r900/link_2.stl" )"
                             R"(scale="1e308 1e308 1e308"/>)"));
  AddUrdfCell(root, "cylinder", Link2Collision(R"(<cylinder radius="0.05" length="1e308"/>)"));
  AddUrdfCell(root, "nan_box", Link2Collision(R"(<box size="nan 0.1 0.1"/>)"));
  AddUrdfCell(root, "bogus", Link2Collision("<bogus/>"));
  AddUrdfCell(root, "empty", Link2Collision(""));
  TestServer server(root);
  ASSERT_TRUE(GetCell(server, "paper").ok());  // loaded before the clocks run
  for (const Case& c : cases) {
    SCOPED_TRACE(c.id);
    for (int attempt = 0; attempt < 2; ++attempt) {  // the second from the kept failure
      const Clock::time_point start = Clock::now();
      const grpc::Status status = GetCell(server, c.id, 10);
      EXPECT_LT(SecondsSince(start), 2.0 * CELLPATH_SLOWDOWN);
      EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
      EXPECT_NE(status.error_message().find(c.fragment), std::string::npos)
          << status.error_message();
    }
    const Clock::time_point start = Clock::now();
    EXPECT_TRUE(GetCell(server, "paper").ok());
    EXPECT_LT(SecondsSince(start), 1.0 * CELLPATH_SLOWDOWN);
    EXPECT_EQ(HealthStatus(server.channel()), 1);
  }
  const Clock::time_point list_start = Clock::now();
  grpc::Status listed;
  const v1::ListCellsResponse list = List(server, &listed);
  ASSERT_TRUE(listed.ok()) << listed.error_message();
  EXPECT_LT(SecondsSince(list_start), 0.5 * CELLPATH_SLOWDOWN);
  for (const Case& c : cases) {
    SCOPED_TRACE(c.id);
    const v1::CellSummary* summary = Find(list, c.id);
    ASSERT_NE(summary, nullptr);
    EXPECT_EQ(summary->load_state(), v1::CELL_LOAD_STATE_FAILED);
    EXPECT_NE(summary->load_error().find(c.fragment), std::string::npos) << summary->load_error();
  }
  EXPECT_EQ(server.server().cells().load_count(), static_cast<int>(cases.size()) + 1);
}

TEST(CellLoadingTest, AFailedLoadIsKeptUntilAFileItReadChanges) {
  TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  const fs::path yaml = fs::path(root) / "paper" / "cell.yaml";
  const std::string good = ReadFile(yaml);
  WriteFile(yaml, good + "\nunknown_key: 1\n");
  TestServer server(root);
  const grpc::Status first = GetCell(server, "paper");
  EXPECT_EQ(first.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(first.error_message().find("unknown_key"), std::string::npos) << first.error_message();
  for (int i = 0; i < 5; ++i) {
    const grpc::Status again = GetCell(server, "paper");
    EXPECT_EQ(again.error_code(), first.error_code());
    EXPECT_EQ(again.error_message(), first.error_message());
  }
  grpc::Status listed;
  v1::ListCellsResponse list = List(server, &listed);
  EXPECT_EQ(Find(list, "paper")->load_state(), v1::CELL_LOAD_STATE_FAILED);
  EXPECT_NE(Find(list, "paper")->load_error().find("unknown_key"), std::string::npos);
  EXPECT_EQ(server.server().cells().load_count(), 1);  // read once, not on every request
  WriteFile(yaml, good);
  // Listed as not loaded once a file changed (the next request loads it again).
  list = List(server, &listed);
  EXPECT_EQ(Find(list, "paper")->load_state(), v1::CELL_LOAD_STATE_NOT_LOADED);
  EXPECT_TRUE(Find(list, "paper")->load_error().empty()) << Find(list, "paper")->load_error();
  EXPECT_TRUE(GetCell(server, "paper").ok());
  EXPECT_EQ(server.server().cells().load_count(), 2);
  list = List(server, &listed);
  EXPECT_EQ(Find(list, "paper")->load_state(), v1::CELL_LOAD_STATE_LOADED);
  // A loaded cell's file changes: not loaded any more.
  WriteFile(fs::path(root) / "paper" / "cell.yaml", good + "\n# touched\n");
  list = List(server, &listed);
  EXPECT_EQ(Find(list, "paper")->load_state(), v1::CELL_LOAD_STATE_NOT_LOADED);
}

TEST(CellLoadingTest, ALoadBeyondTheLoadBudgetFailsAndIsTriedAgainAfterTheRetryTime) {
  TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  testing::AddSheetCell(root, "sheet", 700);
  ServerOptions options = TestServer::Options(root);
  options.cell_cache.load_budget_s = 0.2;
  options.cell_cache.retry_s = 1;
  TestServer server(options);
  const grpc::Status status = GetCell(server, "sheet");
  const Clock::time_point failed = Clock::now();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << status.error_message();
  EXPECT_NE(status.error_message().find("--cell-load-s"), std::string::npos)
      << status.error_message();
  EXPECT_EQ(GetCell(server, "sheet").error_message(), status.error_message());
  EXPECT_EQ(server.server().cells().load_count(), 1);
  // Not the cell's own failure (the budget may have gone waiting for a mesh worker): tried
  // again after retry_s.
  std::this_thread::sleep_until(failed + std::chrono::milliseconds(1100));
  EXPECT_EQ(GetCell(server, "sheet").error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(server.server().cells().load_count(), 2);
}

TEST(CellLoadingTest, LoadedCellsStayWithinTheMemoryBudgetLeastRecentlyUsedFirst) {
  TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  testing::AddSheetCell(root, "small", 10);
  ServerOptions options = TestServer::Options(root);
  options.cell_cache.memory_budget_bytes = 1;  // room for the newest cell alone
  TestServer server(options);
  CellCache& cache = server.server().cells();
  ASSERT_TRUE(GetCell(server, "paper").ok());
  EXPECT_EQ(cache.loaded_count(), 1);
  const std::size_t paper_bytes = cache.memory_bytes();
  EXPECT_GT(paper_bytes, 1u << 20);
  ASSERT_TRUE(GetCell(server, "small").ok());
  EXPECT_EQ(cache.loaded_count(), 1);  // paper unloaded
  EXPECT_EQ(cache.load_count(), 2);
  ASSERT_TRUE(GetCell(server, "small").ok());
  EXPECT_EQ(cache.load_count(), 2);  // cached
  ASSERT_TRUE(GetCell(server, "paper").ok());
  EXPECT_EQ(cache.load_count(), 3);  // loaded again
  EXPECT_EQ(cache.loaded_count(), 1);
  EXPECT_EQ(cache.memory_bytes(), paper_bytes);

  // With room for both, both stay.
  options.cell_cache.memory_budget_bytes = std::size_t{1} << 30;
  TestServer roomy(options);
  ASSERT_TRUE(GetCell(roomy, "paper").ok());
  ASSERT_TRUE(GetCell(roomy, "small").ok());
  EXPECT_EQ(roomy.server().cells().loaded_count(), 2);
}

// A root of 100 cells (copies of the repository's three): a listing reads their headers only
// (no cell is loaded, whatever the cells hold), names each one's robot, and the cache's own
// listing stops at its interrupt. The time is printed, not asserted (bench/cells_bench
// measures it).
TEST(CellLoadingTest, AListingOfAHundredCellsReadsHeadersOnlyAndStopsAtItsInterrupt) {
  TempFolder folder;
  const fs::path root = folder.path() / "cells";
  fs::create_directories(root);
  fs::create_directory_symlink(fs::path(CELLPATH_SOURCE_DIR) / "meshes", folder.path() / "meshes");
  const std::array<std::string, 3> sources = {"paper", "deburring", "violations"};
  for (const std::string& source : sources) {
    fs::copy(testing::kSourceCells + "/" + source, root / source, fs::copy_options::recursive);
  }
  for (int i = 3; i < 100; ++i) {
    char id[16];
    std::snprintf(id, sizeof id, "cell%03d", i);
    // violations names ../paper/robot: a copy of it finds the root's paper cell.
    fs::copy(root / sources[i % 3], root / id, fs::copy_options::recursive);
  }
  TestServer server(root.string());
  for (int pass = 0; pass < 2; ++pass) {  // headers read, then known
    const Clock::time_point start = Clock::now();
    grpc::Status listed;
    const v1::ListCellsResponse list = List(server, &listed);
    std::printf("ListCells of 100 cells (pass %d): %.1f ms\n", pass + 1, SecondsSince(start) * 1e3);
    ASSERT_TRUE(listed.ok()) << listed.error_message();
    ASSERT_EQ(list.cells_size(), 100);
    for (const v1::CellSummary& c : list.cells()) {
      EXPECT_EQ(c.load_state(), v1::CELL_LOAD_STATE_NOT_LOADED) << c.cell_id();
      EXPECT_FALSE(c.robot_name().empty()) << c.cell_id();
      EXPECT_TRUE(c.load_error().empty()) << c.cell_id() << ": " << c.load_error();
    }
    EXPECT_EQ(Find(list, "cell004")->robot_name(), Find(list, "deburring")->robot_name());
    EXPECT_NE(Find(list, "deburring")->robot_name(), Find(list, "paper")->robot_name());
  }
  EXPECT_EQ(server.server().cells().load_count(), 0);
  EXPECT_EQ(server.server().cells().loaded_count(), 0);

  // The listing checks its interrupt between cells: an expired deadline stops it.
  absl::StatusOr<std::unique_ptr<CellCache>> cache = CellCache::Create(root.string());
  ASSERT_TRUE(cache.ok()) << cache.status();
  const core::Interrupt expired(core::Interrupt::Clock::now() - std::chrono::seconds(1));
  const absl::StatusOr<std::vector<CellListing>> stopped = (*cache)->List(&expired);
  EXPECT_EQ(stopped.status().code(), absl::StatusCode::kDeadlineExceeded) << stopped.status();
  const absl::StatusOr<std::vector<CellListing>> whole = (*cache)->List();
  ASSERT_TRUE(whole.ok()) << whole.status();
  EXPECT_EQ(whole->size(), 100u);
}

// A cell whose URDF is a FIFO (nobody writes): the listing must not wait on it (it blocked
// in open() before, past the call's deadline, holding a worker).
TEST(CellLoadingTest, AListingDoesNotBlockOnAUrdfThatIsAFifo) {
  TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  fs::copy(fs::path(root) / "paper", fs::path(root) / "fifo", fs::copy_options::recursive);
  const fs::path urdf = fs::path(root) / "fifo" / "robot" / "kr6_r900.urdf";
  fs::remove(urdf);
  ASSERT_EQ(::mkfifo(urdf.c_str(), 0600), 0);
  TestServer server(root);
  grpc::Status listed;
  const v1::ListCellsResponse list = List(server, &listed, 2 * CELLPATH_SLOWDOWN);
  // Unblock a reader stuck in open() (the bug) so that the server can stop.
  const int unblock = ::open(urdf.c_str(), O_WRONLY | O_NONBLOCK);
  if (unblock >= 0) ::close(unblock);
  ASSERT_TRUE(listed.ok()) << listed.error_message();
  ASSERT_NE(Find(list, "fifo"), nullptr);
  EXPECT_EQ(Find(list, "fifo")->robot_name(), "");
  EXPECT_FALSE(Find(list, "paper")->robot_name().empty());
}

// A cell a request holds stays alive and whole while the cache unloads others past its
// budget; it is counted in the budget until it is released, then unloaded.
TEST(CellLoadingTest, ACellHeldByARequestStaysAliveAndIsUnloadedOnceReleased) {
  TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  testing::AddSheetCell(root, "small", 10);
  CellCacheOptions options;
  options.memory_budget_bytes = 1;  // room for the newest cell alone
  absl::StatusOr<std::unique_ptr<CellCache>> cache = CellCache::Create(root, options);
  ASSERT_TRUE(cache.ok()) << cache.status();
  CellCache::Result held = (*cache)->Get("paper");
  ASSERT_TRUE(held.ok()) << held.status();
  const std::size_t paper_bytes = (*cache)->memory_bytes();
  CellCache::Result small = (*cache)->Get("small");
  ASSERT_TRUE(small.ok()) << small.status();
  EXPECT_EQ((*cache)->loaded_count(), 2);  // paper is held: not unloaded under the job
  EXPECT_GT((*cache)->memory_bytes(), paper_bytes);
  // The held cell still answers as loaded (its world has its bodies).
  EXPECT_EQ((*held)->cell().name, "paper");
  EXPECT_GT((*held)->world().memory_bytes(), 0u);
  // Another request for paper shares the held copy (no second load).
  EXPECT_EQ((*cache)->Get("paper")->get(), held->get());
  EXPECT_EQ((*cache)->load_count(), 2);
  held = absl::CancelledError("released");
  small = absl::CancelledError("released");
  ASSERT_TRUE((*cache)->Get("small").ok());  // evicts what nobody holds, the LRU first
  EXPECT_EQ((*cache)->loaded_count(), 1);
  EXPECT_EQ((*cache)->load_count(), 2);
}

// --preload: health is NOT_SERVING until each listed cell's load has ended; then SERVING,
// the cells are loaded, and a request for one loads nothing again. An unknown id is refused
// at start, naming the flag.
TEST(CellLoadingTest, PreloadLoadsTheCellsWhileHealthIsNotServing) {
  TempFolder folder;
  const std::string root = testing::CopyPaperCell(folder);
  testing::AddSheetCell(root, "sheet", 10);
  ServerOptions options = TestServer::Options(root);
  options.preload = {"paper", "sheet"};  // a load takes far longer than a health check
  TestServer server(options);
  EXPECT_TRUE(server.server().preloading());
  EXPECT_EQ(HealthStatus(server.channel()), 2);  // NOT_SERVING
  const PreloadReport report = server.server().WaitForPreload();
  EXPECT_FALSE(server.server().preloading());
  EXPECT_EQ(report.requested, 2);
  EXPECT_EQ(report.loaded, 2);
  EXPECT_TRUE(report.errors.empty());
  EXPECT_EQ(report.resident, 2);
  EXPECT_EQ(report.memory_bytes, server.server().cells().memory_bytes());
  EXPECT_EQ(HealthStatus(server.channel()), 1);  // SERVING
  EXPECT_EQ(server.server().cells().load_count(), 2);
  EXPECT_TRUE(GetCell(server, "sheet").ok());
  EXPECT_EQ(server.server().cells().load_count(), 2);  // preloaded: no load on first use

  ServerOptions all = TestServer::Options(root);
  all.preload_all = true;
  TestServer everything(all);
  const PreloadReport every = everything.server().WaitForPreload();
  EXPECT_EQ(every.requested, 2);
  EXPECT_EQ(every.loaded, 2);
  EXPECT_EQ(HealthStatus(everything.channel()), 1);

  ServerOptions unknown = TestServer::Options(root);
  unknown.preload = {"paper", "nosuchcell"};
  const absl::StatusOr<std::unique_ptr<CellpathServer>> refused = CellpathServer::Start(unknown);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(refused.status().message().find("--preload"), std::string::npos) << refused.status();
  EXPECT_NE(refused.status().message().find("nosuchcell"), std::string::npos) << refused.status();
}

}  // namespace
}  // namespace cellpath::server
