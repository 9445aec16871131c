#include "server/cell_cache.h"

#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <system_error>
#include <utility>

#include "absl/strings/str_cat.h"

namespace cellpath::server {
namespace fs = std::filesystem;

absl::StatusOr<std::unique_ptr<CellCache>> CellCache::Create(const std::string& root,
                                                             const core::MeshSandbox* sandbox) {
  std::error_code error;
  const fs::path canonical = fs::canonical(root, error);
  if (error) return absl::NotFoundError(absl::StrCat("cells root '", root, "' not found"));
  if (!fs::is_directory(canonical, error)) {
    return absl::InvalidArgumentError(absl::StrCat("cells root '", root, "' is not a folder"));
  }
  return std::unique_ptr<CellCache>(new CellCache(canonical.string(), sandbox));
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

absl::StatusOr<std::shared_ptr<const core::PreparedCell>> CellCache::Get(
    const std::string& cell_id, const core::Interrupt* interrupt) {
  absl::StatusOr<std::string> directory = CellDirectory(cell_id);
  if (!directory.ok()) return directory.status();
  std::shared_ptr<Slot> slot;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    std::shared_ptr<Slot>& entry = slots_[*directory];
    if (entry == nullptr) entry = std::make_shared<Slot>();
    slot = entry;
  }
  std::lock_guard<std::mutex> lock(slot->mutex);
  if (slot->cell != nullptr) {
    std::vector<std::string> paths;
    paths.reserve(slot->stamps.size());
    for (const FileStamp& s : slot->stamps) paths.push_back(s.path);
    if (Stamp(paths) == slot->stamps) return slot->cell;
  }
  // Stamp before loading: a file changed during the load makes the next request reload.
  core::CellLoadOptions load;
  load.sandbox = sandbox_;
  load.interrupt = interrupt;
  absl::StatusOr<std::unique_ptr<const core::PreparedCell>> loaded =
      core::PreparedCell::Load(*directory, load);
  {
    std::lock_guard<std::mutex> count(mutex_);
    ++loads_;
  }
  if (!loaded.ok()) {
    slot->cell.reset();
    return absl::Status(loaded.status().code(),
                        absl::StrCat("cell '", cell_id, "': ", loaded.status().message()));
  }
  std::shared_ptr<const core::PreparedCell> cell = std::move(*loaded);
  slot->stamps = Stamp(cell->files());
  slot->cell = std::move(cell);
  return slot->cell;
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
  std::lock_guard<std::mutex> lock(mutex_);
  return loads_;
}

}  // namespace cellpath::server
