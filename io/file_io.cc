#include "io/file_io.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "core/error.h"

namespace ssme {

void WriteFileAtomic(const std::string& path, std::string_view bytes) {
  namespace fs = std::filesystem;
  static std::atomic<uint64_t> counter{0};
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) {
    fs::create_directories(target.parent_path(), ec);
    if (ec) {
      throw UsageError(
          fmt::format("cannot create folder {}: {}", target.parent_path().string(), ec.message()));
    }
  }
  const std::string temp = fmt::format("{}.tmp.{}.{}", path, ::getpid(), counter++);
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw UsageError(fmt::format("cannot write {}: {}", temp, std::strerror(errno)));
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string message = std::strerror(errno);
      ::close(fd);
      ::unlink(temp.c_str());
      throw UsageError(fmt::format("cannot write {}: {}", temp, message));
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string message = std::strerror(errno);
    ::unlink(temp.c_str());
    throw UsageError(fmt::format("cannot write {}: {}", temp, message));
  }
  fs::rename(temp, target, ec);
  if (ec) {
    ::unlink(temp.c_str());
    throw UsageError(fmt::format("cannot rename {} to {}: {}", temp, path, ec.message()));
  }
}

FolderProbe ProbeFolder(const std::string& path) {
  namespace fs = std::filesystem;
  FolderProbe probe;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec) {
    const int error = ec.value();
    if (error == ENOENT) {
      // A link whose target is gone is a mistake, not an absent folder.
      std::error_code link_ec;
      if (fs::is_symlink(fs::symlink_status(path, link_ec))) {
        probe.kind = FolderProbe::Kind::kProblem;
        probe.problem = "a dangling symbolic link";
      }
      return probe;
    }
    probe.kind = FolderProbe::Kind::kProblem;
    probe.problem = error == ELOOP     ? "a symbolic-link loop"
                    : error == ENOTDIR ? "not a folder (a component of the path is a file)"
                                       : fmt::format("unreadable ({})", ec.message());
    return probe;
  }
  if (!fs::is_directory(status)) {
    probe.kind = FolderProbe::Kind::kProblem;
    probe.problem = fs::is_regular_file(status) ? "a regular file, not a folder" : "not a folder";
    return probe;
  }
  // Listing is what the readers do next; an unreadable folder would otherwise look empty.
  fs::directory_iterator listing(path, ec);
  if (ec) {
    probe.kind = FolderProbe::Kind::kProblem;
    probe.problem = fmt::format("unreadable ({})", ec.message());
    return probe;
  }
  probe.kind = FolderProbe::Kind::kFolder;
  return probe;
}

std::string ReadFileToString(const std::string& path, size_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) {
    throw InputError(fmt::format("{}: no such file", path));
  }
  if (!fs::is_regular_file(status)) {
    throw InputError(fmt::format("{}: not a regular file", path));
  }
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(fmt::format("{}: cannot read its size: {}", path, ec.message()));
  // Checked before reading: a sparse or huge file is refused without touching its contents.
  if (size > max_bytes) {
    throw InputError(fmt::format("{}: file is {} bytes, larger than the limit of {} bytes", path,
                                 size, max_bytes));
  }
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
  if (!file) throw InputError(fmt::format("{}: cannot open: {}", path, std::strerror(errno)));
  std::string data(static_cast<size_t>(size), '\0');
  const size_t got = size > 0 ? std::fread(data.data(), 1, data.size(), file.get()) : 0;
  if (got != data.size()) {
    throw InputError(fmt::format("{}: read {} of {} bytes (file changed or read error)", path, got,
                                 data.size()));
  }
  // The file may have grown since stat(): more data than announced means it is being written.
  if (std::fgetc(file.get()) != EOF) {
    throw InputError(fmt::format("{}: file grew while it was read", path));
  }
  return data;
}

std::string UnsafeDisplayNameReason(std::string_view name) {
  // A display name may hold '/' ("<script>alert(1)</script>", "DECA / coarse"): it never becomes
  // a path. Path-like pieces are still refused ("../x", ".", a leading '/', any '\\'), so no later
  // use can leave --out with it or read it as a Windows path.
  if (name.empty()) return "it is empty";
  if (name.find('\\') != std::string_view::npos) return "it contains a backslash";
  if (name.front() == '/') return "it starts with a path separator";
  size_t begin = 0;
  while (begin <= name.size()) {
    const size_t end = std::min(name.find('/', begin), name.size());
    const std::string_view part = name.substr(begin, end - begin);
    if (part == "." || part == "..") {
      return fmt::format("it contains a '{}' path component", part);
    }
    begin = end + 1;
  }
  std::string as_file(name);
  for (char& c : as_file) {
    if (c == '/') c = '_';
  }
  if (as_file.front() == '.') as_file.insert(0, "x");
  return UnsafeFileNameReason(as_file);
}

std::string UnsafeFileNameReason(std::string_view name) {
  if (name.empty()) return "it is empty";
  if (name.size() > kMaxSafeNameBytes) {
    return fmt::format("it is {} bytes long, more than {}", name.size(), kMaxSafeNameBytes);
  }
  for (const char c : name) {
    if (c == '/' || c == '\\') return "it contains a path separator";
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) return "it contains a control character";
  }
  if (name == "." || name == "..") return "it is a relative directory";
  if (name.front() == '.') return "it starts with '.'";
  // Names are written into JSON outputs: bytes that are not UTF-8 would come back changed.
  for (size_t i = 0; i < name.size();) {
    const unsigned char lead = static_cast<unsigned char>(name[i]);
    const size_t length = lead < 0x80           ? 1
                          : (lead >> 5) == 0x6  ? 2
                          : (lead >> 4) == 0xe  ? 3
                          : (lead >> 3) == 0x1e ? 4
                                                : 0;
    if (length == 0 || i + length > name.size()) return "it is not valid UTF-8";
    uint32_t code = length == 1 ? lead : lead & (0x7f >> length);
    for (size_t k = 1; k < length; ++k) {
      const unsigned char c = static_cast<unsigned char>(name[i + k]);
      if ((c >> 6) != 0x2) return "it is not valid UTF-8";
      code = (code << 6) | (c & 0x3f);
    }
    static constexpr uint32_t kMinCode[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (code < kMinCode[length] || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff)) {
      return "it is not valid UTF-8";  // overlong, out of range or a surrogate
    }
    i += length;
  }
  return {};
}

}  // namespace ssme
