#pragma once
// The cells a server knows: folders under its cells root with a cell.yaml. A cell loads on
// first use (core::PreparedCell::Load: cell, IK solver, collision world) on a loader thread
// of the cache, under a load budget, and is shared read-only between concurrent requests; it
// reloads when cell.yaml or a file it names changes on disk (modification time or size).
// A failed load is kept, with the files it read, until one of them changes: a broken cell
// is not read again on every request. A failure that is not the cell's own (the load
// budget, a mesh worker that could not start, memory) is tried again after
// max(30 s, load budget), so that a cell recovers once the cause is gone. Loaded cells are kept
// least recently used first within a memory budget. Callers wait for a load without holding a
// thread (Acquire), and a listing never waits for one (List). Every path a request names is
// confined to the root.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "core/cell/prepared_cell.h"
#include "core/common/interrupt.h"

namespace cellpath::server {

struct CellCacheOptions {
  /// Most memory the loaded cells may hold [bytes] (collision models and meshes, as
  /// estimated); beyond it the least recently used cells no request holds are unloaded. A
  /// cell bigger than the budget still loads (and then stays alone).
  std::size_t memory_budget_bytes = std::size_t{2} << 30;
  /// Longest a cell's load may take [s]: then it stops and fails (FAILED_PRECONDITION),
  /// and the failure is kept for max(30 s, this) or until a file of the cell changes.
  double load_budget_s = 120;
  /// A failure that is not the cell's own is kept for max(this, load_budget_s) [s], then
  /// the next request loads again: a cell that keeps failing costs a load now and then, and
  /// recovers once the cause is gone.
  double retry_s = 30;
  /// Cells loading at once.
  int load_threads = 2;
  /// Parses the cells' meshes in worker processes under limits (core/scene/mesh_sandbox.h;
  /// not owned, outlives the cache); null: in process.
  const core::MeshSandbox* sandbox = nullptr;
};

/// What a listing says of a cell without loading it.
struct CellListing {
  enum class State { kNotLoaded, kLoading, kLoaded, kFailed };
  std::string id;
  State state = State::kNotLoaded;
  std::string name, description;  ///< from cell.yaml (read alone, cheaply), when it has them
  std::string robot_name;         ///< the URDF's robot name (read alone when not loaded)
  absl::Status error;             ///< kFailed: the load's error; else a problem reading cell.yaml
};

class CellCache {
 public:
  using Clock = std::chrono::steady_clock;
  using Result = absl::StatusOr<std::shared_ptr<const core::PreparedCell>>;
  using Callback = std::function<void(Result)>;

  /// @returns NotFoundError / InvalidArgumentError when `root` is not a readable folder.
  static absl::StatusOr<std::unique_ptr<CellCache>> Create(const std::string& root,
                                                           const CellCacheOptions& options = {});
  /// Shutdown().
  ~CellCache();

  /// Calls `done` with the cell `cell_id` (a folder name under the root): at once, on the
  /// calling thread, when it is loaded and unchanged (or its failure is kept and its files
  /// unchanged) or the id is bad; else from a loader thread once its load has ended. `done`
  /// must be quick (post the work that follows elsewhere).
  /// Errors: InvalidArgumentError for an id that is empty, has a '/', is '.' or '..', or
  /// resolves outside the root; NotFoundError for no such folder or no cell.yaml in it; the
  /// loader's error for a broken cell (with its file, line and key); FailedPreconditionError
  /// when the load exceeded the load budget; UnavailableError once the cache shuts down.
  /// @returns the wait's id for Abandon when `done` waits for a load, else 0.
  std::uint64_t Acquire(const std::string& cell_id, Callback done);

  /// Stops the wait `waiter` (an id from Acquire; 0 or a wait that has ended: nothing): its
  /// callback runs now, on this thread, with CancelledError. The load goes on. A call calls
  /// it when it is cancelled, so that calls that gave up hold nothing while a load lasts.
  void Abandon(std::uint64_t waiter);

  /// Callbacks waiting for loads, for tests.
  int waiting() const;

  /// Acquire, waiting on the calling thread until the load ends or `wait` fires (then its
  /// DeadlineExceededError / CancelledError; the load goes on). For tests and tools.
  Result Get(const std::string& cell_id, const core::Interrupt& wait = core::Interrupt());

  /// The cells under the root, sorted by id, with what is known of them now. Never waits
  /// for a load, never starts one; reads each cell.yaml that changed since the last listing
  /// (its header only: core::ReadCellHeader). `interrupt` (may be null) is checked between
  /// cells: @returns its DeadlineExceededError / CancelledError once it fires.
  absl::StatusOr<std::vector<CellListing>> List(const core::Interrupt* interrupt = nullptr);

  /// The ids of the folders under the root that have a cell.yaml, sorted.
  std::vector<std::string> ListIds() const;

  /// The absolute path of `relative`, a path relative to `cell`'s folder that a request names
  /// in `field`. @returns InvalidArgumentError for an empty or absolute path, a ".."
  /// component, or a path resolving outside the cells root; NotFoundError when it does not
  /// exist.
  absl::StatusOr<std::string> ResolveCellPath(const core::PreparedCell& cell,
                                              const std::string& relative,
                                              const std::string& field) const;

  /// Stops the loads in progress (their interrupt fires), fails their waiters with
  /// UnavailableError and joins the loader threads. Acquire fails from then on.
  void Shutdown();

  /// The canonical cells root.
  const std::string& root() const { return root_; }
  /// The sandbox that parses meshes (the cells' and the requests'); null: in process.
  const core::MeshSandbox* mesh_sandbox() const { return options_.sandbox; }
  /// How many times cells were loaded (first loads and reloads, failed or not).
  int load_count() const;
  /// Cells loaded now, and the memory they hold as estimated [bytes].
  int loaded_count() const;
  std::size_t memory_bytes() const;

 private:
  struct FileStamp {
    std::string path;
    std::int64_t mtime_ns = -1;
    std::int64_t size = -1;
    friend bool operator==(const FileStamp&, const FileStamp&) = default;
  };
  enum class State { kNotLoaded, kLoading, kLoaded, kFailed };
  struct Slot {
    std::string id;
    State state = State::kNotLoaded;
    std::shared_ptr<const core::PreparedCell> cell;  // kLoaded
    absl::Status error;                              // kFailed
    // kFailed: when a failure that is not the cell's own (the load budget, a mesh worker
    // that could not start, the server's memory) is tried again; max() for the cell's own.
    Clock::time_point retry_at = Clock::time_point::max();
    std::vector<FileStamp> stamps;                            // kLoaded, kFailed: the files read
    std::size_t bytes = 0;                                    // kLoaded
    std::uint64_t last_used = 0;                              // kLoaded: LRU tick
    std::vector<std::pair<std::uint64_t, Callback>> waiters;  // kLoading: id, callback
  };
  // cell.yaml's name and description, kept with the stamp of the file they came from.
  struct Summary {
    FileStamp stamp;
    std::string name, description, robot_name;
    absl::Status error;
  };

  CellCache(std::string root, const CellCacheOptions& options);
  // The canonical folder of a cell id, confined to the root.
  absl::StatusOr<std::string> CellDirectory(const std::string& cell_id) const;
  static std::vector<FileStamp> Stamp(const std::vector<std::string>& files);
  static bool Unchanged(const std::vector<FileStamp>& stamps);
  bool InsideRoot(const std::string& canonical) const;
  void LoadLoop();
  void Load(const std::string& directory);
  // Unloads least recently used cells nobody holds until the budget holds; mutex_ held.
  void EvictLocked();
  Summary ReadSummary(const std::string& directory, const FileStamp& stamp) const;

  const std::string root_;
  const CellCacheOptions options_;
  std::atomic<bool> stopping_{false};
  mutable std::mutex mutex_;  // guards everything below
  std::condition_variable load_ready_;
  std::map<std::string, Slot> slots_;  // by canonical directory
  std::map<std::string, Summary> summaries_;
  std::deque<std::string> load_queue_;  // directories to load
  std::vector<std::thread> loaders_;
  std::size_t bytes_ = 0;
  std::uint64_t tick_ = 0;
  std::uint64_t next_waiter_ = 0;  // the last wait's id
  int loads_ = 0;
  bool shut_down_ = false;
};

}  // namespace cellpath::server
