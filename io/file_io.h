#pragma once

// Whole-file reading and writing, and the rule for names that become file names: every reader
// and writer of the project goes through these.
//
// Writes are atomic: the bytes go to a temporary file in the destination's folder, are flushed to
// disk (fsync), and the temporary is renamed over the destination. rename(2) within one file
// system is atomic, so an interrupted run leaves either the old file, the complete new one, or a
// stray "<name>.tmp.<pid>.<n>" that no reader mistakes for output.
// Reads are size-limited: the size is checked before a byte is read (protocol 6.5).

#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>

namespace ssme {

// Closes a std::FILE owned by a std::unique_ptr.
struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};

// Creates the parent folders as needed. Throws UsageError (the --out folder cannot be written)
// naming the path and the system error.
void WriteFileAtomic(const std::string& path, std::string_view bytes);

// Reads a whole file into memory; InputError if it does not exist, is not a regular file, or is
// larger than max_bytes (guards against e.g. a 2 GB sparse file posing as a mesh).
std::string ReadFileToString(const std::string& path, size_t max_bytes = size_t{1} << 30);

// What a path that should be a folder is. Absent (nothing there, no link) is a state of its own:
// a missing sequence folder means missing frames (protocol 2.9). Anything else that is not a
// listable folder is a problem, described in `problem` ("a regular file, not a folder", "a
// symbolic-link loop", "unreadable (Permission denied)", "a dangling symbolic link"), so that
// callers refuse it instead of taking it for an absent one.
struct FolderProbe {
  enum class Kind { kAbsent, kFolder, kProblem };
  Kind kind = Kind::kAbsent;
  std::string problem;
};
FolderProbe ProbeFolder(const std::string& path);

// Sequence ids, method names, subjects, segments and frame names become file or folder names
// (outputs never leave --out). Returns "" when `name` is one safe path component, else
// why not: empty, longer than kMaxSafeNameBytes bytes, "." or "..", a leading '.', a '/' or '\\',
// a control character (< 0x20 or 0x7f), or bytes that are not UTF-8 (names go into JSON outputs).
inline constexpr size_t kMaxSafeNameBytes = 128;
std::string UnsafeFileNameReason(std::string_view name);
// Why `name` cannot be a display name (a method name), or "" if it can (protocol 5.7): the
// file-name rules with '/' allowed, except a leading '/', a "." or ".." component between slashes,
// and any '\\'.
std::string UnsafeDisplayNameReason(std::string_view name);

}  // namespace ssme
