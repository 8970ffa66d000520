#include "core/error.h"

#include <catch2/catch.hpp>
#include <string>

namespace ssme {
namespace {

TEST_CASE("PrintableMessage keeps one line and no terminal control") {
  CHECK(PrintableMessage("pred/a: frame 1: bad") == "pred/a: frame 1: bad");
  CHECK(PrintableMessage("name\nsecond line") == "name\\nsecond line");
  CHECK(PrintableMessage("a\tb\rc") == "a\\tb\\rc");
  CHECK(PrintableMessage("\x1b[31mred") == "\\x1b[31mred");
  CHECK(PrintableMessage(std::string("nul\0byte", 8)) == "nul\\x00byte");
  CHECK(PrintableMessage("del\x7f") == "del\\x7f");
  // A backslash is doubled, so "\n" typed in a name stays apart from an escaped newline.
  CHECK(PrintableMessage("a\\nb") == "a\\\\nb");
  CHECK(PrintableMessage("caf\xc3\xa9 \xe2\x80\x94") == "caf\xc3\xa9 \xe2\x80\x94");
}

}  // namespace
}  // namespace ssme
