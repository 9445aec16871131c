#include "server/cell_cache.h"

#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <system_error>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/cell/cell_header.h"

namespace cellpath::server {
namespace fs = std::filesystem;
namespace {

// Whether a load's failure comes from the cell's files (kept until one of them changes)
// rather than from the server's state at the time (the load budget, spent perhaps waiting
// for a mesh worker; a worker that could not start; memory; an internal error).
bool TheCellsOwnFailure(absl::StatusCode code) {
  return code == absl::StatusCode::kInvalidArgument || code == absl::StatusCode::kNotFound ||
         code == absl::StatusCode::kOutOfRange || code == absl::StatusCode::kPermissionDenied ||
         code == absl::StatusCode::kUnimplemented;
}

// The memory a loaded cell holds [bytes], as estimated: its collision models (FCL's own
// count), the scene's meshes and a fixed part for the rest (robot, IK, names).
std::size_t EstimateBytes(const core::PreparedCell& cell) {
  std::size_t bytes = cell.world().memory_bytes() + (std::size_t{1} << 20);
  for (const core::BodyDescription& body : cell.scene().bodies) {
    bytes += body.mesh.vertices.capacity() * sizeof(core::Vector3) +
             body.mesh.triangles.capacity() * sizeof(std::array<int, 3>);
  }
  return bytes;
}

}  // namespace

absl::StatusOr<std::unique_ptr<CellCache>> CellCache::Create(const std::string& root,
                                                             const CellCacheOptions& options) {
  std::error_code error;
  const fs::path canonical = fs::canonical(root, error);
  if (error) return absl::NotFoundError(absl::StrCat("cells root '", root, "' not found"));
  if (!fs::is_directory(canonical, error)) {
    return absl::InvalidArgumentError(absl::StrCat("cells root '", root, "' is not a folder"));
  }
  return std::unique_ptr<CellCache>(new CellCache(canonical.string(), options));
}

CellCache::CellCache(std::string root, const CellCacheOptions& options)
    : root_(std::move(root)), options_(options) {
  const int threads = std::max(1, options_.load_threads);
  for (int i = 0; i < threads; ++i) loaders_.emplace_back([this] { LoadLoop(); });
}

CellCache::~CellCache() { Shutdown(); }

void CellCache::Shutdown() {
  std::vector<Callback> failed;
  {
    const std::lock_guard lock(mutex_);
    if (shut_down_) return;
    shut_down_ = true;
    stopping_ = true;
    load_queue_.clear();
    for (auto& [directory, slot] : slots_) {
      if (slot.state != State::kLoading) continue;
      for (auto& [id, waiter] : slot.waiters) failed.push_back(std::move(waiter));
      slot.waiters.clear();
    }
  }
  load_ready_.notify_all();
  for (std::thread& t : loaders_) {
    if (t.joinable()) t.join();
  }
  for (Callback& waiter : failed) {
    waiter(absl::UnavailableError("the server is shutting down"));
  }
}

bool CellCache::InsideRoot(const std::string& canonical) const {
  return canonical.size() > root_.size() && canonical.compare(0, root_.size(), root_) == 0 &&
         (root_.back() == '/' || canonical[root_.size()] == '/');
}

absl::StatusOr<std::string> CellCache::CellDirectory(const std::string& cell_id) const {
  if (cell_id.empty()) return absl::InvalidArgumentError("cell_id is empty");
  if (cell_id.size() > 255 || cell_id == "." || cell_id == ".." ||
      cell_id.find_first_of(std::string("/\\\0", 3)) != std::string::npos) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cell_id '", cell_id.substr(0, 255),
        "' must be the name of a folder under the cells root (no '/', '..' or absolute path)"));
  }
  const fs::path path = fs::path(root_) / cell_id;
  std::error_code error;
  if (!fs::exists(fs::symlink_status(path, error))) {
    return absl::NotFoundError(absl::StrCat("cell '", cell_id, "' not found under the cells root"));
  }
  const fs::path canonical = fs::canonical(path, error);
  if (error) {
    return absl::NotFoundError(
        absl::StrCat("cell '", cell_id, "' not found (a symbolic link to nothing)"));
  }
  if (!InsideRoot(canonical.string())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cell_id '", cell_id, "' resolves outside the cells root (a symbolic link out of it)"));
  }
  if (!fs::is_regular_file(canonical / "cell.yaml", error)) {
    return absl::NotFoundError(absl::StrCat("cell '", cell_id, "' has no cell.yaml"));
  }
  return canonical.string();
}

std::vector<CellCache::FileStamp> CellCache::Stamp(const std::vector<std::string>& files) {
  std::vector<FileStamp> stamps;
  stamps.reserve(files.size());
  for (const std::string& file : files) {
    FileStamp stamp;
    stamp.path = file;
    struct stat info;
    if (::stat(file.c_str(), &info) == 0) {
      stamp.mtime_ns =
          static_cast<std::int64_t>(info.st_mtim.tv_sec) * 1'000'000'000 + info.st_mtim.tv_nsec;
      stamp.size = static_cast<std::int64_t>(info.st_size);
    }
    stamps.push_back(stamp);
  }
  return stamps;
}

bool CellCache::Unchanged(const std::vector<FileStamp>& stamps) {
  std::vector<std::string> paths;
  paths.reserve(stamps.size());
  for (const FileStamp& s : stamps) paths.push_back(s.path);
  return Stamp(paths) == stamps;
}

std::uint64_t CellCache::Acquire(const std::string& cell_id, Callback done) {
  absl::StatusOr<std::string> directory = CellDirectory(cell_id);
  if (!directory.ok()) {
    done(directory.status());
    return 0;
  }
  std::vector<FileStamp> stamps;
  bool shut_down = false;
  {
    const std::lock_guard lock(mutex_);
    shut_down = shut_down_;
  }
  if (shut_down) {  // called back without the lock, as every callback is
    done(absl::UnavailableError("the server is shutting down"));
    return 0;
  }
  {
    const std::lock_guard lock(mutex_);
    Slot& slot = slots_[*directory];
    slot.id = cell_id;
    if (slot.state == State::kLoading) {
      slot.waiters.emplace_back(++next_waiter_, std::move(done));
      return next_waiter_;
    }
    stamps = slot.stamps;
  }
  // Stat the files outside the lock (a cell names a few dozen).
  const bool unchanged = !stamps.empty() && Unchanged(stamps);
  Result ready = absl::UnknownError("");
  {
    const std::lock_guard lock(mutex_);
    if (shut_down_) {
      ready = absl::UnavailableError("the server is shutting down");
    } else {
      Slot& slot = slots_[*directory];
      if (slot.state == State::kLoading) {
        slot.waiters.emplace_back(++next_waiter_, std::move(done));
        return next_waiter_;
      }
      if (unchanged && slot.stamps == stamps && slot.state == State::kLoaded) {
        slot.last_used = ++tick_;
        ready = slot.cell;
        EvictLocked();  // cells released since the last load
      } else if (unchanged && slot.stamps == stamps && slot.state == State::kFailed &&
                 Clock::now() < slot.retry_at) {
        ready = slot.error;
      } else {
        // Not loaded, changed, or unloaded since: (re)load it.
        if (slot.state == State::kLoaded) bytes_ -= slot.bytes;
        slot.state = State::kLoading;
        slot.cell.reset();
        slot.bytes = 0;
        slot.waiters.emplace_back(++next_waiter_, std::move(done));
        load_queue_.push_back(*directory);
        load_ready_.notify_one();
        return next_waiter_;
      }
    }
  }
  done(std::move(ready));
  return 0;
}

void CellCache::Abandon(std::uint64_t waiter) {
  if (waiter == 0) return;
  Callback done;
  {
    const std::lock_guard lock(mutex_);
    for (auto& [directory, slot] : slots_) {
      if (slot.state != State::kLoading) continue;
      auto it = std::find_if(slot.waiters.begin(), slot.waiters.end(),
                             [waiter](const auto& w) { return w.first == waiter; });
      if (it == slot.waiters.end()) continue;
      done = std::move(it->second);
      slot.waiters.erase(it);
      break;
    }
  }
  if (done) done(absl::CancelledError("the call stopped waiting for the cell's load"));
}

int CellCache::waiting() const {
  const std::lock_guard lock(mutex_);
  int count = 0;
  for (const auto& [directory, slot] : slots_) count += static_cast<int>(slot.waiters.size());
  return count;
}

CellCache::Result CellCache::Get(const std::string& cell_id, const core::Interrupt& wait) {
  struct Waiter {
    std::mutex mutex;
    std::condition_variable done;
    std::optional<Result> result;
  };
  auto waiter = std::make_shared<Waiter>();
  const std::uint64_t id = Acquire(cell_id, [waiter](Result result) {
    const std::lock_guard lock(waiter->mutex);
    waiter->result = std::move(result);
    waiter->done.notify_all();
  });
  std::unique_lock lock(waiter->mutex);
  while (!waiter->result) {
    if (absl::Status s = wait.Check("wait for the cell's load"); !s.ok()) {
      lock.unlock();
      Abandon(id);  // its callback takes the lock
      return s;
    }
    waiter->done.wait_for(lock, std::chrono::milliseconds(10));
  }
  return std::move(*waiter->result);
}

void CellCache::LoadLoop() {
  for (;;) {
    std::string directory;
    {
      std::unique_lock lock(mutex_);
      load_ready_.wait(lock, [&] { return stopping_ || !load_queue_.empty(); });
      if (stopping_) return;
      directory = std::move(load_queue_.front());
      load_queue_.pop_front();
    }
    Load(directory);
  }
}

void CellCache::Load(const std::string& directory) {
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(options_.load_budget_s));
  const core::Interrupt interrupt(deadline, &stopping_);
  // What the load reads (cell.yaml at least, whatever it got to), stamped before the load:
  // a file changed during a failed load makes the next request load again.
  const std::string cell_file = (fs::path(directory) / "cell.yaml").string();
  std::vector<FileStamp> before = Stamp({cell_file});
  std::vector<std::string> files_read;
  core::CellLoadOptions load;
  load.interrupt = &interrupt;
  load.sandbox = options_.sandbox;
  load.files_read = &files_read;
  absl::StatusOr<std::unique_ptr<const core::PreparedCell>> loaded =
      core::PreparedCell::Load(directory, load);
  if (loaded.ok()) {
    if (absl::Status s = interrupt.Check("cell's load"); !s.ok()) loaded = s;
  }
  std::vector<std::pair<std::uint64_t, Callback>> waiters;
  Result result = absl::UnknownError("");
  {
    const std::lock_guard lock(mutex_);
    ++loads_;
    Slot& slot = slots_[directory];
    waiters = std::move(slot.waiters);
    slot.waiters.clear();
    if (loaded.ok()) {
      std::shared_ptr<const core::PreparedCell> cell = std::move(*loaded);
      slot.state = State::kLoaded;
      slot.stamps = Stamp(cell->files());
      slot.bytes = EstimateBytes(*cell);
      slot.last_used = ++tick_;
      slot.cell = cell;
      bytes_ += slot.bytes;
      EvictLocked();
      result = std::move(cell);
    } else {
      absl::Status error = loaded.status();
      if (error.code() == absl::StatusCode::kDeadlineExceeded && !stopping_) {
        error = absl::FailedPreconditionError(absl::StrFormat(
            "the cell's load took more than the server's load budget of %g s (cellpathd "
            "--cell-load-s); it is tried again after %g s: retry later",
            options_.load_budget_s, std::max(options_.retry_s, options_.load_budget_s)));
      }
      error = absl::Status(error.code(), absl::StrCat("cell '", slot.id, "': ", error.message()));
      if (stopping_) {
        slot.state = State::kNotLoaded;  // not the cell's fault: nothing to keep
        slot.stamps.clear();
      } else {
        slot.state = State::kFailed;
        slot.error = error;
        slot.retry_at = TheCellsOwnFailure(error.code())
                            ? Clock::time_point::max()
                            : Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                 std::chrono::duration<double>(std::max(
                                                     options_.retry_s, options_.load_budget_s)));
        // cell.yaml as it was before the load, the other files as they are now.
        slot.stamps = std::move(before);
        files_read.erase(std::remove(files_read.begin(), files_read.end(), cell_file),
                         files_read.end());
        for (FileStamp& stamp : Stamp(files_read)) slot.stamps.push_back(std::move(stamp));
      }
      result = error;
    }
  }
  for (auto& [id, waiter] : waiters) waiter(result);
}

void CellCache::EvictLocked() {
  while (bytes_ > options_.memory_budget_bytes) {
    Slot* oldest = nullptr;
    for (auto& [directory, slot] : slots_) {
      if (slot.state != State::kLoaded || slot.cell.use_count() > 1) continue;
      if (oldest == nullptr || slot.last_used < oldest->last_used) oldest = &slot;
    }
    // Keep the newest cell loaded however big it is; the others are held by requests.
    if (oldest == nullptr || oldest->last_used == tick_) return;
    bytes_ -= oldest->bytes;
    oldest->state = State::kNotLoaded;
    oldest->cell.reset();
    oldest->bytes = 0;
    oldest->stamps.clear();
  }
}

CellCache::Summary CellCache::ReadSummary(const std::string& directory,
                                          const FileStamp& stamp) const {
  Summary summary;
  summary.stamp = stamp;
  absl::StatusOr<core::CellHeader> header = core::ReadCellHeader(directory);
  if (header.ok()) {
    summary.name = header->name;
    summary.description = header->description;
    summary.robot_name = header->robot_name;
  } else {
    summary.error = header.status();
  }
  return summary;
}

absl::StatusOr<std::vector<CellListing>> CellCache::List(const core::Interrupt* interrupt) {
  std::vector<CellListing> listings;
  for (const std::string& id : ListIds()) {
    if (interrupt != nullptr) {
      if (absl::Status s = interrupt->Check("listing the cells"); !s.ok()) return s;
    }
    absl::StatusOr<std::string> directory = CellDirectory(id);
    if (!directory.ok()) continue;
    CellListing listing;
    listing.id = id;
    const FileStamp stamp = Stamp({(fs::path(*directory) / "cell.yaml").string()}).front();
    // A loaded or failed cell whose files changed since is listed as not loaded: the next
    // request loads it again. (Stat the files outside the lock.)
    std::vector<FileStamp> files;
    {
      const std::lock_guard lock(mutex_);
      auto it = slots_.find(*directory);
      if (it != slots_.end()) files = it->second.stamps;
    }
    const bool changed = !files.empty() && !Unchanged(files);
    {
      const std::lock_guard lock(mutex_);
      auto it = slots_.find(*directory);
      if (it != slots_.end() &&
          !(changed && it->second.stamps == files && it->second.state != State::kLoading)) {
        const Slot& slot = it->second;
        switch (slot.state) {
          case State::kNotLoaded:
            break;
          case State::kLoading:
            listing.state = CellListing::State::kLoading;
            break;
          case State::kLoaded:
            listing.state = CellListing::State::kLoaded;
            listing.name = slot.cell->cell().name;
            listing.description = slot.cell->cell().description;
            listing.robot_name = slot.cell->cell().robot.name();
            break;
          case State::kFailed:
            listing.state = CellListing::State::kFailed;
            listing.error = slot.error;
            break;
        }
      }
      if (listing.state == CellListing::State::kLoaded) {
        listings.push_back(std::move(listing));
        continue;
      }
      auto known = summaries_.find(*directory);
      if (known != summaries_.end() && known->second.stamp == stamp) {
        listing.name = known->second.name;
        listing.description = known->second.description;
        listing.robot_name = known->second.robot_name;
        if (listing.state != CellListing::State::kFailed) listing.error = known->second.error;
        listings.push_back(std::move(listing));
        continue;
      }
    }
    Summary summary = ReadSummary(*directory, stamp);
    listing.name = summary.name;
    listing.description = summary.description;
    listing.robot_name = summary.robot_name;
    if (listing.state != CellListing::State::kFailed) listing.error = summary.error;
    {
      const std::lock_guard lock(mutex_);
      summaries_[*directory] = std::move(summary);
    }
    listings.push_back(std::move(listing));
  }
  return listings;
}

std::vector<std::string> CellCache::ListIds() const {
  std::vector<std::string> ids;
  std::error_code error;
  for (fs::directory_iterator it(root_, error), end; !error && it != end; it.increment(error)) {
    const std::string name = it->path().filename().string();
    if (CellDirectory(name).ok()) ids.push_back(name);
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

absl::StatusOr<std::string> CellCache::ResolveCellPath(const core::PreparedCell& cell,
                                                       const std::string& relative,
                                                       const std::string& field) const {
  if (relative.empty()) return absl::InvalidArgumentError(absl::StrCat(field, " is empty"));
  const fs::path path(relative);
  if (path.is_absolute() || relative.find('\0') != std::string::npos) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, " '", relative, "' must be a path relative to the cell folder, not absolute"));
  }
  for (const fs::path& part : path) {
    if (part == "..") {
      return absl::InvalidArgumentError(
          absl::StrCat(field, " '", relative, "' must not contain '..'"));
    }
  }
  const fs::path joined = fs::path(cell.cell().directory) / path;
  std::error_code error;
  const fs::path canonical = fs::canonical(joined, error);
  if (error) {
    return absl::NotFoundError(absl::StrCat(field, " '", relative, "' not found in cell '",
                                            fs::path(cell.cell().directory).filename().string(),
                                            "'"));
  }
  if (!InsideRoot(canonical.string())) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, " '", relative, "' resolves outside the cells root (a symbolic link out of it)"));
  }
  if (!fs::is_regular_file(canonical, error)) {
    return absl::InvalidArgumentError(absl::StrCat(field, " '", relative, "' is not a file"));
  }
  return canonical.string();
}

int CellCache::load_count() const {
  const std::lock_guard lock(mutex_);
  return loads_;
}

int CellCache::loaded_count() const {
  const std::lock_guard lock(mutex_);
  int n = 0;
  for (const auto& [directory, slot] : slots_) n += slot.state == State::kLoaded ? 1 : 0;
  return n;
}

std::size_t CellCache::memory_bytes() const {
  const std::lock_guard lock(mutex_);
  return bytes_;
}

}  // namespace cellpath::server
