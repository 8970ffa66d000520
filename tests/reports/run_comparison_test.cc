#include "reports/run_comparison.h"

#include <catch2/catch.hpp>
#include <sstream>

#include "core/error.h"
#include "reports/terminal_table.h"
#include "sample_results.h"

using namespace ssme;
using test::SampleEntry;

TEST_CASE("Run comparison: entries matched by id, A - B per region, SSME_h and CD") {
  // Run A: a, b, only_a; run B: b, a (other order), only_b. SampleRegion's SSME_h is
  // ssme * (0.5, 1, 1.5) and the regions scale face by (1, 0.8, 0.6, 1.2, 1.5).
  const std::vector<EntryResult> a = {SampleEntry("A", "a", "sequence", 2.0, 1.0),
                                      SampleEntry("B", "b", "sequence", 3.0, 2.0),
                                      SampleEntry("X", "only_a", "sequence", 1.0, 1.0)};
  std::vector<EntryResult> b = {SampleEntry("B", "b", "sequence", 2.5, std::nullopt),
                                SampleEntry("A", "a", "sequence", 1.0, 1.5),
                                SampleEntry("Y", "only_b", "sequence", 1.0, 1.0)};
  for (EntryResult& entry : b) entry.config.cd_every = 10;  // another option: compared, listed
  const RunComparison c = CompareRuns(a, b, "runA", "runB");
  CHECK(c.only_a == std::vector<std::string>{"only_a"});
  CHECK(c.only_b == std::vector<std::string>{"only_b"});
  REQUIRE(c.entries.size() == 2);
  CHECK(c.entries[0].a->method.id == "a");  // A's order
  CHECK(c.entries[0].b->method.id == "a");
  REQUIRE(c.config_differences.size() == 1);
  CHECK(c.config_differences[0].field == "cd_every");
  CHECK(c.config_differences[0].a == "1");
  CHECK(c.config_differences[0].b == "10");
  REQUIRE(c.regions.size() == 5);
  const RegionDelta& face = c.entries[0].regions[0];
  CHECK(face.region == "face");
  CHECK(*face.ssme.Difference() == 1.0);
  CHECK(*face.cd.Difference() == -0.5);
  REQUIRE(face.ssme_h.size() == 3);
  CHECK(*face.ssme_h[2].Difference() == Approx(1.5));  // (2 - 1) * 1.5
  const RegionDelta& nose = c.entries[0].regions[2];
  CHECK(*nose.ssme.Difference() == Approx(0.6));
  // b's CD is null in run B: the difference is null, the reason kept.
  const RegionDelta& b_face = c.entries[1].regions[0];
  CHECK_FALSE(b_face.cd.Difference().has_value());
  CHECK(b_face.cd.b_reason == "not modelled by the prediction");
  CHECK(*b_face.ssme.Difference() == Approx(0.5));

  const ordered_json json = RunComparisonJson(c);
  CHECK(json["schema"] == "ssme-run-comparison/1");
  CHECK(json["difference"] == "a - b");
  CHECK(json["a"]["run"] == "runA");
  CHECK(json["b"]["config"]["cd_every"] == 10);
  CHECK(json["config_differences"][0]["field"] == "cd_every");
  CHECK(json["only_b"] == ordered_json::array({"only_b"}));
  const ordered_json& a_face = json["entries"][0]["regions"]["face"];
  CHECK(a_face["ssme"]["a"] == 2.0);
  CHECK(a_face["ssme"]["b"] == 1.0);
  CHECK(a_face["ssme"]["difference"] == 1.0);
  CHECK(a_face["ssme_h"]["difference"].size() == 3);
  const ordered_json& b_cd = json["entries"][1]["regions"]["face"]["cd"];
  CHECK(b_cd["b"].is_null());
  CHECK(b_cd["b_reason"] == "not modelled by the prediction");
  CHECK(b_cd["difference"].is_null());
  CHECK_FALSE(b_cd.contains("a_reason"));

  const std::string text = RunComparisonText(c);
  std::stringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("A: ", 0) != 0 && line.rfind("B: ", 0) != 0) CHECK(TerminalWidth(line) <= 100);
  }
  CHECK(text.find("\n  cd_every: 1 (A) vs 10 (B)\n") != std::string::npos);
  CHECK(text.find("Only in A: only_a") != std::string::npos);
  // Entry a, face: SSME 2 vs 1, largest SSME_h difference +1.5 (h = 3), CD 1 vs 1.5.
  CHECK(text.find("a      face       2.000     1.000    +1.000     +1.500     1.000     1.500    "
                  "-0.500") != std::string::npos);
  const std::string markdown = RunComparisonMarkdown(c);
  CHECK(markdown.find("| a | A | face | 2.000 | 1.000 | +1.000 | +1.500 (3) | 1.000 | 1.500 | "
                      "-0.500 |") != std::string::npos);
  CHECK(markdown.find("| b | B | face | 3.000 | 2.500 | +0.500 | +0.750 (3) | 2.000 | - | - |") !=
        std::string::npos);
}

TEST_CASE("Run comparison: refused without common entries or with a mixed run") {
  const std::vector<EntryResult> a = {SampleEntry("A", "a", "sequence", 2.0, 1.0)};
  const std::vector<EntryResult> b = {SampleEntry("B", "b", "sequence", 2.0, 1.0)};
  CHECK_THROWS_WITH(CompareRuns(a, b, "x", "y"),
                    Catch::Contains("x and y have no entry id in common"));
  std::vector<EntryResult> mixed = {SampleEntry("A", "a", "sequence", 2.0, 1.0),
                                    SampleEntry("B", "b", "sequence", 2.0, 1.0)};
  mixed[1].config.stride = 2;
  CHECK_THROWS_WITH(CompareRuns(mixed, a, "x", "y"), Catch::Contains("stride is 1"));
  CHECK_THROWS_AS(CompareRuns({}, a, "x", "y"), InputError);
}
