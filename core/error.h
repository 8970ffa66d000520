#pragma once

// Error types shared by every module. The CLI maps them to the exit codes of protocol 6:
// UsageError -> 2, InputError -> 3, anything else -> 1.

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ssme {

// Invalid input data: a malformed or inconsistent file, a NaN, a bad index, a camera behind the
// mesh, mismatched frames. The message names the file and the line (or byte offset, or frame).
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// Several independent input problems found in one pass (the failed pairs of a run, protocol 6.8):
// each problem is one line of its own; what() is the summary followed by the problems, one per
// line.
class InputErrors : public InputError {
 public:
  InputErrors(std::string summary, std::vector<std::string> problems);
  const std::string& summary() const { return summary_; }
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::string summary_;
  std::vector<std::string> problems_;
};

// A command line that cannot be carried out as given.
class UsageError : public std::runtime_error {
 public:
  explicit UsageError(const std::string& message) : std::runtime_error(message) {}
};

// `message` as one printable line for a terminal (protocol 6.4): a name read from the inputs may
// hold a newline or an escape sequence, which must neither split the one-line error nor drive the
// terminal. Control characters (< 0x20, 0x7f) become \n, \r, \t or \xHH and a backslash
// becomes \\; other bytes, UTF-8 included, are kept.
std::string PrintableMessage(std::string_view message);

}  // namespace ssme
