#pragma once

// Atomic file output (issue 7.2): the bytes go to a temporary file in the destination's folder,
// are flushed to disk (fsync), and the temporary is renamed over the destination. rename(2) within
// one file system is atomic, so an interrupted run leaves either the old file, the complete new
// one, or a stray "<name>.tmp.<pid>.<n>" that no reader mistakes for output.

#include <string>
#include <string_view>

namespace ssme {

// Creates the parent folders as needed. Throws UsageError (the --out folder cannot be written)
// naming the path and the system error.
void WriteFileAtomic(const std::string& path, std::string_view bytes);

// Reads a whole file; throws InputError naming the path when it cannot be read.
std::string ReadWholeFile(const std::string& path);

}  // namespace ssme
