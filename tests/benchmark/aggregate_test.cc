#include "benchmark/aggregate.h"

#include <catch2/catch.hpp>

using namespace ssme;

namespace {

RegionResult Region(const std::string& name, std::vector<std::optional<double>> ssme_h,
                    double coverage, std::optional<CdStats> cd, std::string reason = "") {
  RegionResult r;
  r.name = name;
  r.ssme_h = std::move(ssme_h);
  double sum = 0;
  for (const auto& v : r.ssme_h) {
    if (v) {
      sum += *v;
      ++r.windows_used;
    }
  }
  if (r.windows_used > 0) {
    r.ssme = sum / r.windows_used;
  } else {
    r.ssme_reason = reason;
  }
  r.coverage = coverage;
  r.cd = cd;
  if (!cd) r.cd_reason = reason.empty() ? "no cd" : reason;
  r.counts_per_h.assign(r.ssme_h.size(), 1);
  return r;
}

}  // namespace

TEST_CASE("protocol 4: SSME_h is averaged over the sequences where it is defined") {
  SequenceResult a, b;
  a.id = "a";
  b.id = "b";
  a.regions = {Region("face", {1.0, 2.0, std::nullopt}, 0.9, CdStats{1, 2, 3, 10}),
               Region("ears", {std::nullopt, std::nullopt, std::nullopt}, 0.1, std::nullopt,
                      "coverage 0.1 below min_coverage 0.5")};
  b.regions = {Region("face", {3.0, std::nullopt, std::nullopt}, 0.5, std::nullopt),
               Region("ears", {std::nullopt, std::nullopt, std::nullopt}, 0.2, std::nullopt,
                      "coverage 0.1 below min_coverage 0.5")};
  const auto summary = AggregateSequences({a, b}, {"face", "ears"}, 3);
  REQUIRE(summary.size() == 2);
  const RegionResult& face = summary[0];
  REQUIRE(face.ssme_h[0].has_value());
  CHECK(*face.ssme_h[0] == 2.0);  // (1 + 3) / 2
  CHECK(*face.ssme_h[1] == 2.0);  // only a
  CHECK_FALSE(face.ssme_h[2].has_value());
  CHECK(face.counts_per_h == std::vector<int>{2, 1, 0});
  CHECK(face.windows_used == 2);
  REQUIRE(face.ssme.has_value());
  CHECK(*face.ssme == 2.0);
  // Not the mean of the per-sequence SSME-bars (1.5 and 3 -> 2.25): protocol 4.
  CHECK(*face.ssme != Approx(2.25));
  CHECK(face.sequences_used == 2);
  CHECK(face.coverage == Approx(0.7));
  REQUIRE(face.cd.has_value());
  CHECK(face.cd->mean == 1.0);
  CHECK(face.cd->median == 2.0);
  CHECK(face.cd->std == 3.0);
  CHECK(face.cd->count == 1);

  const RegionResult& ears = summary[1];
  CHECK_FALSE(ears.ssme.has_value());
  CHECK(ears.ssme_reason == "coverage 0.1 below min_coverage 0.5");
  CHECK(ears.ssme_h.size() == 3);
  CHECK(ears.windows_used == 0);
  CHECK(ears.coverage == Approx(0.15));
  CHECK_FALSE(ears.cd.has_value());
  CHECK(ears.cd_reason == "coverage 0.1 below min_coverage 0.5");
}

TEST_CASE("Aggregation: CD statistics are means of per-sequence statistics") {
  SequenceResult a, b;
  a.regions = {Region("face", {1.0}, 1, CdStats{1.0, 0.5, 0.25, 100})};
  b.regions = {Region("face", {1.0}, 1, CdStats{3.0, 1.5, 0.75, 7})};
  const auto summary = AggregateSequences({a, b}, {"face"}, 1);
  CHECK(summary[0].cd->mean == 2.0);
  CHECK(summary[0].cd->median == 1.0);
  CHECK(summary[0].cd->std == 0.5);
  CHECK(summary[0].cd->count == 2);
}

TEST_CASE("Aggregation: differing reasons give a generic one; mismatches are rejected") {
  SequenceResult a, b;
  a.regions = {Region("face", {std::nullopt}, 0, std::nullopt, "reason one")};
  b.regions = {Region("face", {std::nullopt}, 0, std::nullopt, "reason two")};
  const auto summary = AggregateSequences({a, b}, {"face"}, 1);
  CHECK(summary[0].ssme_reason == "no sequence has a defined SSME_h");
  CHECK_THROWS_AS(AggregateSequences({a}, {"eyes"}, 1), std::invalid_argument);
  CHECK_THROWS_AS(AggregateSequences({a}, {"face"}, 2), std::invalid_argument);
  const auto empty = AggregateSequences({}, {"face"}, 2);
  CHECK_FALSE(empty[0].ssme.has_value());
  CHECK(empty[0].ssme_reason == "no sequences evaluated");
  CHECK(empty[0].coverage == 0);
}
