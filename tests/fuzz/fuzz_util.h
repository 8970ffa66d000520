#pragma once

// Helpers for libFuzzer targets whose entry points read files (ReadJsonFile, LoadGroundTruth,
// the adapters' side files): each input is written to a file in a per-process scratch folder
// (in /dev/shm when it exists, so a run does not wear the disk) before the reader is called.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

namespace ssme::fuzz {

// The scratch folder of this process, created on first use and removed at exit.
inline const std::string& ScratchDir() {
  static const std::string dir = [] {
    const char* base = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
    std::string pattern = std::string(base) + "/ssme_fuzz_XXXXXX";
    if (!mkdtemp(pattern.data())) std::abort();
    static const std::string copy = pattern;
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(copy, ec);
    });
    return pattern;
  }();
  return dir;
}

// Writes `data` to `path` (truncating); aborts on failure, which is a harness bug, not a finding.
inline void WriteFile(const std::string& path, std::string_view data) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) std::abort();
  if (!data.empty() && std::fwrite(data.data(), 1, data.size(), file) != data.size()) std::abort();
  std::fclose(file);
}

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return std::string_view(reinterpret_cast<const char*>(data), size);
}

}  // namespace ssme::fuzz
