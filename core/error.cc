#include "core/error.h"

#include <fmt/format.h>

#include <utility>

namespace ssme {
namespace {

std::string JoinLines(const std::string& summary, const std::vector<std::string>& problems) {
  std::string text = summary;
  for (const std::string& problem : problems) text += "\n" + problem;
  return text;
}

}  // namespace

InputErrors::InputErrors(std::string summary, std::vector<std::string> problems)
    : InputError(JoinLines(summary, problems)),
      summary_(std::move(summary)),
      problems_(std::move(problems)) {}

std::string PrintableMessage(std::string_view message) {
  std::string out;
  out.reserve(message.size());
  for (const char c : message) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7f) {
      out += fmt::format("\\x{:02x}", u);
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace ssme
