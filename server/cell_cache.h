#pragma once
// The cells a server knows: folders under its cells root with a cell.yaml. A cell loads on
// first use (core::PreparedCell::Load: cell, IK solver, collision world) and is shared
// read-only between concurrent requests; it reloads when cell.yaml or a file it names
// changes on disk (modification time or size). Every path a request names is confined to
// the cells root.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/cell/prepared_cell.h"

namespace cellpath::server {

class CellCache {
 public:
  /// `sandbox` (may be null: in process; not owned, outlives the cache) parses the cells'
  /// meshes in worker processes under limits.
  /// @returns NotFoundError / InvalidArgumentError when `root` is not a readable folder.
  static absl::StatusOr<std::unique_ptr<CellCache>> Create(
      const std::string& root, const core::MeshSandbox* sandbox = nullptr);

  /// The cell `cell_id` (a folder name under the root), loaded or from the cache. A load
  /// stops once `interrupt` (may be null) fires, with its DeadlineExceededError or
  /// CancelledError (core::CellLoadOptions::interrupt); nothing is cached then.
  /// @returns InvalidArgumentError for an id that is empty, has a '/', is '.' or '..', or
  ///          resolves outside the root (a symbolic link out of it); NotFoundError for no
  ///          such folder or no cell.yaml in it; the loader's error for a broken cell (with
  ///          its file, line and key).
  absl::StatusOr<std::shared_ptr<const core::PreparedCell>> Get(
      const std::string& cell_id, const core::Interrupt* interrupt = nullptr);

  /// The ids of the folders under the root that have a cell.yaml, sorted.
  std::vector<std::string> ListIds() const;

  /// The absolute path of `relative`, a path relative to `cell`'s folder that a request names
  /// in `field`. @returns InvalidArgumentError for an empty or absolute path, a ".."
  /// component, or a path resolving outside the cells root; NotFoundError when it does not
  /// exist.
  absl::StatusOr<std::string> ResolveCellPath(const core::PreparedCell& cell,
                                              const std::string& relative,
                                              const std::string& field) const;

  /// The canonical cells root.
  const std::string& root() const { return root_; }
  /// How many times cells were loaded (first loads and reloads), for tests and logs.
  int load_count() const;
  /// The sandbox that parses meshes (the cells' and the requests'); null: in process.
  const core::MeshSandbox* mesh_sandbox() const { return sandbox_; }

 private:
  struct FileStamp {
    std::string path;
    std::int64_t mtime_ns = -1;
    std::int64_t size = -1;
    friend bool operator==(const FileStamp&, const FileStamp&) = default;
  };
  struct Slot {
    std::mutex mutex;  // held while checking stamps and (re)loading this cell
    std::shared_ptr<const core::PreparedCell> cell;
    std::vector<FileStamp> stamps;
  };

  CellCache(std::string root, const core::MeshSandbox* sandbox)
      : root_(std::move(root)), sandbox_(sandbox) {}
  // The canonical folder of a cell id, confined to the root.
  absl::StatusOr<std::string> CellDirectory(const std::string& cell_id) const;
  static std::vector<FileStamp> Stamp(const std::vector<std::string>& files);
  bool InsideRoot(const std::string& canonical) const;

  std::string root_;
  const core::MeshSandbox* sandbox_ = nullptr;
  mutable std::mutex mutex_;  // guards slots_ and loads_
  std::map<std::string, std::shared_ptr<Slot>> slots_;
  int loads_ = 0;
};

}  // namespace cellpath::server
