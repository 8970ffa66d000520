// Statistics of entries over sequences (protocol 8) on constructed results: the bootstrap
// statistic reproduces the 4.1 summary, spreads, paired comparisons with closed-form answers
// (identical entries, constant shifts, exact p-values by hand), view directions of the synthetic
// rig's cameras and the breakdowns.

#include "benchmark/statistics.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "benchmark/aggregate.h"
#include "synthetic/rig.h"

using namespace ssme;

namespace {

RegionResult Region(const std::string& name, std::vector<std::optional<double>> ssme_h,
                    std::optional<double> cd_mean) {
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
    r.ssme_reason = "coverage below min_coverage";
  }
  r.counts_per_h.assign(r.ssme_h.size(), 1);
  r.coverage = 0.8;
  if (cd_mean) {
    r.cd = CdStats{*cd_mean, *cd_mean, 0.1, 100};
  } else {
    r.cd_reason = "no cd";
  }
  return r;
}

// An entry of `values.size()` sequences with face SSME_h = value * (1, 1.1, 1.2) and CD = value.
EntryResult Entry(const std::string& id, const std::vector<double>& values) {
  EntryResult e;
  e.method = MethodInfo{id, "single-image", "perspective", id, id, 0};
  e.config.num_windows = 3;
  e.region_names = {"face"};
  for (size_t s = 0; s < values.size(); ++s) {
    SequenceResult sequence;
    sequence.id = "s" + std::to_string(s);
    const double v = values[s];
    sequence.regions = {Region("face", {v, 1.1 * v, 1.2 * v}, v)};
    e.sequences.push_back(std::move(sequence));
  }
  e.summary = AggregateSequences(e.sequences, e.region_names, 3);
  return e;
}

std::vector<Eigen::Vector3d> CanonicalKeypoints() {
  // NoW keypoints of a face looking along +z, x to the subject's left, y up (synthetic/README),
  // eye and mouth corners in one plane z = 30: the head's axes are the world's.
  return {{-44.5, 26, 30}, {-18.6, 26, 30},  {18.6, 26, 30}, {44.5, 26, 30},
          {0, -21, 60},    {-24.6, -43, 30}, {24.6, -43, 30}};
}

}  // namespace

TEST_CASE("The bootstrap statistic with every sequence once is the 4.1 summary, bit for bit") {
  // Different lengths (nulls at large h), a nulled sequence and a sequence without CD.
  std::vector<SequenceResult> sequences(4);
  sequences[0].regions = {Region("face", {1.25, 2.5, 3.75}, 0.7)};
  sequences[1].regions = {Region("face", {0.3, 0.1, std::nullopt}, std::nullopt)};
  sequences[2].regions = {Region("face", {std::nullopt, std::nullopt, std::nullopt}, 1.9)};
  sequences[3].regions = {Region("face", {2.0 / 3, std::nullopt, std::nullopt}, 0.123)};
  const std::vector<RegionResult> summary = AggregateSequences(sequences, {"face"}, 3);
  const std::vector<uint32_t> ones(4, 1);
  const std::optional<double> ssme = ResampledSummary(sequences, 0, false, ones.data(), 3);
  const std::optional<double> cd = ResampledSummary(sequences, 0, true, ones.data(), 3);
  REQUIRE(ssme);
  REQUIRE(cd);
  CHECK(*ssme == *summary[0].ssme);
  CHECK(*cd == summary[0].cd->mean);
  // Counts are multiplicities: sequence 0 twice, 3 once.
  const std::vector<uint32_t> counts = {2, 0, 0, 1};
  const double h1 = (2 * 1.25 + 2.0 / 3) / 3, h2 = 2.5, h3 = 3.75;
  CHECK(*ResampledSummary(sequences, 0, false, counts.data(), 3) == Approx((h1 + h2 + h3) / 3));
  CHECK(*ResampledSummary(sequences, 0, true, counts.data(), 3) == Approx((2 * 0.7 + 0.123) / 3));
  // Only the nulled sequence drawn: undefined.
  const std::vector<uint32_t> nulled = {0, 0, 4, 0};
  CHECK_FALSE(ResampledSummary(sequences, 0, false, nulled.data(), 3));
}

TEST_CASE("Entry statistics: spread, intervals and their reasons") {
  const EntryResult entry = Entry("a", {1, 2, 3, 4, 10});
  const EntryStatistics stats = ComputeEntryStatistics(entry);
  REQUIRE(stats.regions.size() == 1);
  const RegionStatistics& face = stats.regions[0];
  REQUIRE(face.ssme_spread);
  CHECK(face.ssme_spread->count == 5);
  CHECK(face.ssme_spread->min == Approx(1.1));  // mean of 1, 1.1, 1.2
  CHECK(face.ssme_spread->median == Approx(3.3));
  CHECK(face.ssme_spread->q1 == Approx(2.2));
  CHECK(face.ssme_spread->q3 == Approx(4.4));
  CHECK(face.ssme_spread->max == Approx(11));
  REQUIRE(face.cd_spread);
  CHECK(face.cd_spread->median == 3);
  REQUIRE(face.ssme_ci);
  REQUIRE(face.cd_ci);
  // The interval brackets the reported value and lies within the range of the sequences.
  CHECK(face.ssme_ci->lo <= *entry.summary[0].ssme);
  CHECK(face.ssme_ci->hi >= *entry.summary[0].ssme);
  CHECK(face.cd_ci->lo >= 1);
  CHECK(face.cd_ci->hi <= 10);
  CHECK(face.cd_ci->lo < face.cd_ci->hi);
  // Deterministic.
  const EntryStatistics again = ComputeEntryStatistics(entry);
  CHECK(again.regions[0].ssme_ci->lo == face.ssme_ci->lo);
  CHECK(again.regions[0].ssme_ci->hi == face.ssme_ci->hi);

  const EntryStatistics one = ComputeEntryStatistics(Entry("b", {2}));
  CHECK(one.regions[0].ssme_spread->count == 1);
  CHECK_FALSE(one.regions[0].ssme_ci);
  CHECK(one.regions[0].ssme_ci_reason.find("only 1 sequence") != std::string::npos);
  const EntryStatistics none = ComputeEntryStatistics(Entry("c", {}));
  CHECK_FALSE(none.regions[0].ssme_spread);
  CHECK(none.regions[0].ssme_ci_reason == "no sequence has a value");
}

TEST_CASE("Paired comparison: identical entries differ by 0 with p = 1") {
  const EntryResult a = Entry("a", {1.5, 2.25, 0.75, 3.0, 1.0, 2.0});
  const PairedComparison same = CompareEntriesOn(a, a, "face", false);
  CHECK(same.pairs == 6);
  REQUIRE(same.mean_difference);
  CHECK(*same.mean_difference == 0);
  REQUIRE(same.ci);
  CHECK(same.ci->lo == 0);
  CHECK(same.ci->hi == 0);
  CHECK(same.test.exact);
  CHECK(same.test.p == 1);
  CHECK_FALSE(same.Significant());
  const EntryComparison all = CompareEntries(a, a);
  CHECK(all.common.size() == 6);
  CHECK(all.only_a.empty());
  REQUIRE(all.regions.size() == 1);
  CHECK(all.regions[0].cd.test.p == 1);
}

TEST_CASE("Paired comparison: a constant shift is inside the interval, 0 is not") {
  std::vector<double> base, shifted;
  for (int s = 0; s < 10; ++s) {
    base.push_back(1 + 0.37 * s + 0.2 * std::sin(3.0 * s));
    shifted.push_back(base.back() + 0.25);
  }
  const EntryResult a = Entry("a", base), b = Entry("b", shifted);
  const PairedComparison cd = CompareEntriesOn(a, b, "face", true);
  REQUIRE(cd.mean_difference);
  CHECK(*cd.mean_difference == Approx(-0.25));
  REQUIRE(cd.ci);
  CHECK(cd.ci->lo <= -0.25 + 1e-12);
  CHECK(cd.ci->hi >= -0.25 - 1e-12);
  CHECK(cd.ci->hi < 0);
  // Every difference has the same sign: only the identity and its mirror reach |T|.
  CHECK(cd.test.exact);
  CHECK(cd.test.count == 2);
  CHECK(cd.test.p == 2.0 / 1024);
  CHECK(cd.Significant());
  // SSME: per-sequence SSME-bar differs by 0.25 * 1.1.
  const PairedComparison ssme = CompareEntriesOn(a, b, "face", false);
  CHECK(*ssme.mean_difference == Approx(-0.275));
  CHECK(ssme.ci->hi < 0);

  // Beyond 16 pairs: Monte Carlo, a shift with noise around it.
  std::vector<double> base20, noisy20;
  for (int s = 0; s < 30; ++s) {
    base20.push_back(2 + std::cos(1.3 * s));
    noisy20.push_back(base20.back() + 0.3 + 0.2 * std::sin(2.1 * s));
  }
  const PairedComparison mc =
      CompareEntriesOn(Entry("a", base20), Entry("b", noisy20), "face", true);
  CHECK_FALSE(mc.test.exact);
  CHECK(mc.test.p == 1.0 / (1 + kMonteCarloSignFlips));
  CHECK(mc.ci->lo < -0.3 + 0.2);
  CHECK(mc.ci->hi < 0);
  CHECK(mc.ci->lo < *mc.mean_difference);
  CHECK(mc.ci->hi > *mc.mean_difference);
}

TEST_CASE("Paired comparison: exact p-values by hand, sequences matched by id") {
  // Differences (1, 2, 3): p = 2/8. b lacks a's sequence s3 and has one of its own.
  EntryResult a = Entry("a", {2, 4, 6, 9});
  EntryResult b = Entry("b", {1, 2, 3});
  SequenceResult extra = b.sequences[0];
  extra.id = "only_b";
  b.sequences.push_back(extra);
  const EntryComparison comparison = CompareEntries(a, b);
  CHECK(comparison.common == std::vector<std::string>{"s0", "s1", "s2"});
  CHECK(comparison.only_a == std::vector<std::string>{"s3"});
  CHECK(comparison.only_b == std::vector<std::string>{"only_b"});
  const PairedComparison& cd = comparison.regions[0].cd;
  CHECK(cd.pairs == 3);
  CHECK(*cd.mean_difference == 2);
  CHECK(cd.test.count == 2);
  CHECK(cd.test.total == 8);
  CHECK(cd.test.p == 0.25);
  CHECK_FALSE(cd.Significant());  // three pairs can never reach 5%
  // Differences (1, -1, 2): 6/8.
  const PairedComparison mixed =
      CompareEntriesOn(Entry("a", {2, 1, 4}), Entry("b", {1, 2, 2}), "face", true);
  CHECK(mixed.test.p == 0.75);
  // A single pair: a difference and a p-value, no interval.
  const PairedComparison single = CompareEntriesOn(Entry("a", {2}), Entry("b", {1}), "face", true);
  CHECK(*single.mean_difference == 1);
  CHECK_FALSE(single.ci);
  CHECK(single.test.p == 1);
  // No common sequence.
  EntryResult c = Entry("c", {1});
  c.sequences[0].id = "elsewhere";
  const PairedComparison disjoint = CompareEntriesOn(a, c, "face", false);
  CHECK(disjoint.pairs == 0);
  CHECK_FALSE(disjoint.mean_difference);
  CHECK_FALSE(disjoint.reason.empty());
  CHECK(CompareEntriesOn(a, c, "ears", false).reason.find("not in both") != std::string::npos);
}

TEST_CASE("View direction of the synthetic rig's cameras relative to the head") {
  const synthetic::Rig rig = synthetic::MultifaceRig(1.0);
  const double expected[][2] = {{0, 0}, {40, 0}, {-40, 0}, {0, -25}, {15, 15}};
  REQUIRE(rig.cameras.size() == 5);
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    std::string reason;
    const std::optional<SequenceView> view =
        ViewOfCamera(rig.cameras[c].camera.cam_from_world.rotation, CanonicalKeypoints(), &reason);
    REQUIRE(view);
    INFO("camera " << rig.cameras[c].name);
    CHECK(view->yaw == Approx(expected[c][0]).margin(1e-9));
    CHECK(view->pitch == Approx(expected[c][1]).margin(1e-9));
  }
  // The head turned 20 degrees to its left (about +y): the frontal camera now sees its right
  // cheek, yaw -20.
  const double a = 20 * std::numbers::pi / 180;
  Eigen::Matrix3d turn;
  turn << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  std::vector<Eigen::Vector3d> turned;
  for (const Eigen::Vector3d& p : CanonicalKeypoints()) turned.push_back(turn * p);
  const std::optional<SequenceView> view =
      ViewOfCamera(rig.cameras[0].camera.cam_from_world.rotation, turned, nullptr);
  REQUIRE(view);
  CHECK(view->yaw == Approx(-20).margin(1e-9));
  CHECK(view->pitch == Approx(0).margin(1e-9));

  // The synthetic canonical face's own keypoints (synthetic/canonical_face_data.cc, vertices 33,
  // 133, 362, 263, 2, 61, 291): its mouth corners lie 8 mm in front of the eye corners, so its
  // eye-mouth plane leans back 6.7 degrees and a level camera sees it from 6.7 degrees below.
  const std::vector<Eigen::Vector3d> canonical = {
      {-44.4586, 26.6399, 31.7342}, {-18.5643, 25.8524, 37.5790}, {18.5643, 25.8524, 37.5790},
      {44.4586, 26.6399, 31.7342},  {0, -20.8902, 60.5827},       {-24.5621, -43.4262, 42.8388},
      {24.5621, -43.4262, 42.8388}};
  const std::optional<SequenceView> level =
      ViewOfCamera(rig.cameras[0].camera.cam_from_world.rotation, canonical, nullptr);
  REQUIRE(level);
  CHECK(level->yaw == Approx(0).margin(1e-9));
  CHECK(level->pitch == Approx(-6.698).margin(1e-3));

  std::string reason;
  CHECK_FALSE(ViewOfCamera(Eigen::Matrix3d::Identity(), {}, &reason));
  CHECK(reason.find("keypoints7") != std::string::npos);
  std::vector<Eigen::Vector3d> closed_eyes(7, Eigen::Vector3d(1, 2, 3));
  CHECK_FALSE(ViewOfCamera(Eigen::Matrix3d::Identity(), closed_eyes, &reason));
  CHECK(reason.find("coincide") != std::string::npos);
}

TEST_CASE("Breakdowns: 15-degree view bins and segments, each a 4.1 summary of its sequences") {
  CHECK(ViewBin(0) == 0);
  CHECK(ViewBin(-7.5) == 0);
  CHECK(ViewBin(7.4999) == 0);
  CHECK(ViewBin(7.5) == 1);
  CHECK(ViewBin(40) == 3);
  CHECK(ViewBin(-25) == -2);

  EntryResult entry = Entry("a", {1, 2, 3, 4, 5});
  const double yaws[] = {2, -3, 40, 44, 0};
  const double pitches[] = {0, 0, 0, -25, 0};
  const char* segments[] = {"E001", "E002", "E001", "E002", ""};
  for (size_t s = 0; s < 5; ++s) {
    if (s < 4) entry.sequences[s].view = SequenceView{yaws[s], pitches[s]};
    entry.sequences[s].segment = segments[s];
  }
  const EntryStatistics stats = ComputeEntryStatistics(entry);
  REQUIRE(stats.yaw.size() == 2);
  CHECK(stats.yaw[0].bin == 0);
  CHECK(stats.yaw[0].from == -7.5);
  CHECK(stats.yaw[0].to == 7.5);
  CHECK(stats.yaw[0].sequences == 2);
  CHECK(*stats.yaw[0].ssme[0] == Approx(1.1 * 1.5));
  CHECK(stats.yaw[1].bin == 3);
  CHECK(stats.yaw[1].sequences == 2);
  CHECK(*stats.yaw[1].ssme[0] == Approx(1.1 * 3.5));
  REQUIRE(stats.pitch.size() == 2);
  CHECK(stats.pitch[0].bin == -2);
  CHECK(stats.pitch[0].sequences == 1);
  CHECK(stats.sequences_without_view == 1);
  REQUIRE(stats.segments.size() == 2);
  CHECK(stats.segments[0].segment == "E001");
  CHECK(*stats.segments[0].ssme[0] == Approx(1.1 * 2));
  CHECK(stats.segments[1].segment == "E002");
  CHECK(stats.sequences_without_segment == 1);
}
