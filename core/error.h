#pragma once

// Error types shared by every module. The CLI maps them to the exit codes of SPEC 6:
// UsageError -> 2, InputError -> 3, anything else -> 1.

#include <stdexcept>
#include <string>

namespace ssme {

// Invalid input data: a malformed or inconsistent file, a NaN, a bad index, a camera behind the
// mesh, mismatched frames. The message names the file and the line (or byte offset, or frame).
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// A command line that cannot be carried out as given.
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace ssme
