#pragma once

// Helpers for the io tests: a per-test temporary directory and file writers.

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace ssme::testing {

// A fresh directory under the system temp dir, removed when the test ends.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = std::filesystem::temp_directory_path() /
            ("ssme_io_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string File(const std::string& name) const { return (path_ / name).string(); }
  std::string Write(const std::string& name, const std::string& contents) const {
    const std::string path = File(name);
    std::ofstream out(path, std::ios::binary);
    out << contents;
    REQUIRE(out.good());
    return path;
  }

 private:
  std::filesystem::path path_;
};

inline std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace ssme::testing

// The expression throws ssme::InputError whose message contains `text`.
// (Evaluated twice: once for the type, once for the message, which Catch prints on failure.)
#define CHECK_INPUT_ERROR(expr, text)                         \
  do {                                                        \
    CHECK_THROWS_AS(expr, ssme::InputError);                  \
    CHECK_THROWS_WITH(expr, Catch::Matchers::Contains(text)); \
  } while (false)
