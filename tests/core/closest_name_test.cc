#include "core/closest_name.h"

#include <catch2/catch.hpp>

using namespace ssme;

TEST_CASE("EditDistance counts insertions, deletions and substitutions") {
  CHECK(EditDistance("", "") == 0);
  CHECK(EditDistance("abc", "") == 3);
  CHECK(EditDistance("", "abc") == 3);
  CHECK(EditDistance("kitten", "sitting") == 3);  // 2 substitutions, 1 insertion
  CHECK(EditDistance("adaptor", "adapter") == 1);
  CHECK(EditDistance("flaw", "lawn") == 2);
  CHECK(EditDistance("abc", "abc") == 0);
  CHECK(EditDistance("ab", "ba") == 2);  // no transpositions
}

TEST_CASE("ClosestName: the nearest candidate, the first of equals") {
  const std::vector<std::string> ids = {"synth001--E001_jaw_open--400002",
                                        "synth001--E002_cheek_puff--400027",
                                        "synth002--E001_smile--400009"};
  // A folder named after the segment alone.
  CHECK(ClosestName("E002_cheek_puff", ids) == ids[1]);
  CHECK(ClosestName("synth002--E001_smile--400008", ids) == ids[2]);
  CHECK(ClosestName("x", {}) == "");
  CHECK(ClosestName("ab", {"xb", "ax"}) == "xb");
  CHECK(ClosestName("", {"", "a"}) == "");
}
