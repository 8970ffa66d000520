#include "io/output_set.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "core/error.h"
#include "io/dataset_json.h"
#include "io/file_io.h"

namespace ssme {
namespace {

namespace fs = std::filesystem;

constexpr const char* kLockFile = ".ssme_eval.lock";
constexpr const char* kStagingFolder = ".staging";

// Folders locked by this process: fcntl record locks belong to the process, so a second lock of
// the same file from this process (two evaluations in one Python session) would not conflict.
std::mutex& LockedFoldersMutex() {
  static std::mutex mutex;
  return mutex;
}
std::set<std::string>& LockedFolders() {
  static std::set<std::string> folders;
  return folders;
}

void SyncFolder(const fs::path& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

std::string Generic(const fs::path& path) { return path.lexically_normal().generic_string(); }

// The regular files under `folder` (recursively), relative to `root`.
void ListFiles(const fs::path& root, const fs::path& folder, std::set<std::string>* files) {
  std::error_code ec;
  if (!fs::is_directory(fs::symlink_status(folder, ec))) return;
  for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file(ec)) files->insert(Generic(fs::relative(it->path(), root, ec)));
  }
}

// Removes the empty folders under `folder` (not `folder` itself), deepest first.
void RemoveEmptyFolders(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(fs::symlink_status(folder, ec))) return;
  std::vector<fs::path> folders;
  for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_directory(ec) && !it->is_symlink(ec)) folders.push_back(it->path());
  }
  std::sort(folders.rbegin(), folders.rend());
  for (const fs::path& f : folders) {
    if (fs::is_empty(f, ec)) fs::remove(f, ec);
  }
}

// The output folder a results file or leaderboard.json belongs to, and the file's path in it.
std::pair<fs::path, std::string> OwningFolder(const fs::path& file) {
  const fs::path folder = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  if (folder.filename() == "results") {
    const fs::path root = folder.parent_path().empty() ? fs::path(".") : folder.parent_path();
    return {root, "results/" + file.filename().string()};
  }
  return {folder, file.filename().string()};
}

bool LooksLikeOutputFolder(const fs::path& folder) {
  std::error_code ec;
  return fs::exists(folder / kOutputSetFile, ec) ||
         fs::exists(folder / "cache" / "manifest.json", ec) ||
         fs::exists(folder / "leaderboard.json", ec);
}

}  // namespace

OutputFolderLock::OutputFolderLock(const std::string& out_dir, std::string* warnings) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw UsageError(fmt::format("cannot create folder {}: {}", out_dir, ec.message()));
  const fs::path lock_path = fs::path(out_dir) / kLockFile;
  key_ = Generic(fs::weakly_canonical(lock_path, ec));
  {
    std::lock_guard<std::mutex> guard(LockedFoldersMutex());
    if (!LockedFolders().insert(key_).second) {
      throw UsageError(fmt::format(
          "{} is being written by another evaluation in this process; wait for it to end or give "
          "another output folder",
          out_dir));
    }
  }
  fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const std::string message = std::strerror(errno);
    std::lock_guard<std::mutex> guard(LockedFoldersMutex());
    LockedFolders().erase(key_);
    throw UsageError(fmt::format("cannot write {}: {}", lock_path.string(), message));
  }
  struct flock lock {};
  lock.l_type = F_WRLCK;
  lock.l_whence = SEEK_SET;
  if (::fcntl(fd_, F_SETLK, &lock) == 0) return;
  const int error = errno;
  if (error == EACCES || error == EAGAIN) {
    struct flock holder {};
    holder.l_type = F_WRLCK;
    holder.l_whence = SEEK_SET;
    const bool known = ::fcntl(fd_, F_GETLK, &holder) == 0 && holder.l_type != F_UNLCK;
    ::close(fd_);
    fd_ = -1;
    {
      std::lock_guard<std::mutex> guard(LockedFoldersMutex());
      LockedFolders().erase(key_);
    }
    throw UsageError(fmt::format(
        "{} is being written by another ssme_eval{} (it holds {}); wait for it to end or give "
        "another output folder",
        out_dir, known ? fmt::format(" (process {})", holder.l_pid) : "", lock_path.string()));
  }
  // ENOLCK / EOPNOTSUPP: a file system without record locks (some cluster mounts).
  if (warnings) {
    *warnings += fmt::format(
        "warning: {} cannot be locked ({}); make sure no other run writes {} at the same time\n",
        lock_path.string(), std::strerror(error), out_dir);
  }
}

OutputFolderLock::~OutputFolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the record lock
  std::lock_guard<std::mutex> guard(LockedFoldersMutex());
  LockedFolders().erase(key_);
}

std::optional<std::vector<OutputSetFile>> ReadOutputSet(const std::string& out_dir) {
  const fs::path path = fs::path(out_dir) / kOutputSetFile;
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) return std::nullopt;
  const nlohmann::ordered_json json = ReadJsonFile(path.string(), kMaxOutputJsonBytes);
  std::vector<OutputSetFile> files;
  try {
    if (json.at("schema").get<std::string>() != kOutputSetSchema) {
      throw InputError(fmt::format("{}: not an {} file", path.string(), kOutputSetSchema));
    }
    for (const auto& item : json.at("files")) {
      files.push_back({item.at("path").get<std::string>(), item.at("bytes").get<uint64_t>()});
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: malformed output set: {}", path.string(), e.what()));
  }
  std::sort(files.begin(), files.end(),
            [](const OutputSetFile& a, const OutputSetFile& b) { return a.path < b.path; });
  return files;
}

OutputSetWriter::OutputSetWriter(std::string out_dir, std::vector<std::string> swept,
                                 std::function<bool(const std::string&)> keep)
    : out_dir_(std::move(out_dir)), swept_(std::move(swept)), keep_(std::move(keep)) {
  std::error_code ec;
  fs::remove_all(fs::path(out_dir_) / kStagingFolder, ec);
}

OutputSetWriter::~OutputSetWriter() {
  if (published_) return;
  std::error_code ec;
  fs::remove_all(fs::path(out_dir_) / kStagingFolder, ec);
}

std::string OutputSetWriter::Stage(const std::string& relative, std::string_view bytes) {
  WriteFileAtomic((fs::path(out_dir_) / kStagingFolder / relative).string(), bytes);
  staged_.push_back({Generic(relative), bytes.size()});
  return (fs::path(out_dir_) / relative).string();
}

void OutputSetWriter::Publish() {
  const fs::path out(out_dir_);
  const fs::path staging = out / kStagingFolder;
  std::error_code ec;
  // What the previous set had, read before step 1 removes its list (the members `keep` retains).
  std::set<std::string> previous;
  try {
    if (const auto files = ReadOutputSet(out_dir_)) {
      for (const OutputSetFile& f : *files) previous.insert(f.path);
    }
  } catch (const InputError&) {
  }
  std::vector<OutputSetFile> members = staged_;
  std::set<std::string> staged_paths;
  for (const OutputSetFile& f : staged_) staged_paths.insert(f.path);
  if (keep_) {
    for (const std::string& path : previous) {
      if (staged_paths.count(path) || !keep_(path)) continue;
      const uintmax_t size = fs::file_size(out / path, ec);
      if (ec) continue;
      members.push_back({path, size});
    }
  }
  std::set<std::string> member_paths;
  for (const OutputSetFile& f : members) member_paths.insert(f.path);

  // Step 1.
  fs::remove(out / kOutputSetFile, ec);
  if (ec)
    throw UsageError(
        fmt::format("cannot remove {}: {}", (out / kOutputSetFile).string(), ec.message()));
  SyncFolder(out);
  // Step 2.
  for (const OutputSetFile& f : staged_) {
    const fs::path target = out / f.path;
    fs::create_directories(target.parent_path(), ec);
    if (ec) {
      throw UsageError(
          fmt::format("cannot create folder {}: {}", target.parent_path().string(), ec.message()));
    }
    fs::rename(staging / f.path, target, ec);
    if (ec) {
      throw UsageError(fmt::format("cannot rename {} to {}: {}", (staging / f.path).string(),
                                   target.string(), ec.message()));
    }
  }
  // Step 3.
  // Only the places this writer owns: a leaderboard rebuild leaves results files it was not
  // given on disk (no longer members, so readers refuse them) rather than deleting a run's data.
  std::set<std::string> stale;
  for (const std::string& swept : swept_) {
    if (swept.ends_with('/')) {
      ListFiles(out, out / swept, &stale);
    } else {
      stale.insert(swept);
    }
  }
  for (const std::string& path : stale) {
    if (member_paths.count(path)) continue;
    fs::remove(out / path, ec);
    if (ec)
      throw UsageError(fmt::format("cannot remove {}: {}", (out / path).string(), ec.message()));
  }
  for (const std::string& swept : swept_) {
    if (swept.ends_with('/')) RemoveEmptyFolders(out / swept);
  }
  // Step 4.
  std::sort(members.begin(), members.end(),
            [](const OutputSetFile& a, const OutputSetFile& b) { return a.path < b.path; });
  nlohmann::ordered_json json;
  json["schema"] = kOutputSetSchema;
  json["files"] = nlohmann::ordered_json::array();
  for (const OutputSetFile& f : members) {
    nlohmann::ordered_json item;
    item["path"] = f.path;
    item["bytes"] = f.bytes;
    json["files"].push_back(std::move(item));
  }
  WriteFileAtomic((out / kOutputSetFile).string(),
                  json.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  SyncFolder(out);
  published_ = true;
  fs::remove_all(staging, ec);
}

void CheckCurrentOutput(const std::string& file) {
  // Named members, not a structured binding: the lambda below captures `relative` (clang 14, the
  // fuzz build's compiler, does not capture bindings).
  const std::pair<fs::path, std::string> owner = OwningFolder(fs::path(file));
  const fs::path& folder = owner.first;
  const std::string& relative = owner.second;
  if (!LooksLikeOutputFolder(folder)) return;
  const std::optional<std::vector<OutputSetFile>> set = ReadOutputSet(folder.string());
  if (!set) {
    throw InputError(fmt::format(
        "{}: the output folder {} holds no complete output set ({} is missing: its last run "
        "failed, was stopped or is still running); run it again",
        file, folder.string(), kOutputSetFile));
  }
  const auto it = std::find_if(set->begin(), set->end(),
                               [&](const OutputSetFile& f) { return f.path == relative; });
  if (it == set->end()) {
    throw InputError(fmt::format(
        "{}: not part of the current output set of {} ({} does not list it): an earlier run "
        "wrote it",
        file, folder.string(), (folder / kOutputSetFile).string()));
  }
  std::error_code ec;
  const uintmax_t size = fs::file_size(file, ec);
  if (ec || size != it->bytes) {
    throw InputError(fmt::format("{}: changed since {} listed it ({} bytes listed, {} found)", file,
                                 (folder / kOutputSetFile).string(), it->bytes,
                                 ec ? std::string("none") : std::to_string(size)));
  }
}

}  // namespace ssme
