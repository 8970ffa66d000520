// The statistics primitives of protocol 8 against published values and closed forms: the stream
// (SplitMix64, xoshiro256** and the uniform-index rule), type 7 quantiles, bootstrap resampling
// and the paired sign-flip test (exact enumeration by hand, Monte Carlo against enumeration).

#include "metrics/statistics.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <numeric>

using namespace ssme;

TEST_CASE("SplitMix64 and xoshiro256** give the published outputs") {
  SplitMix64 split(0);  // the reference implementation's outputs for seed 0
  CHECK(split.Next() == 0xE220A8397B1DCDAFull);
  CHECK(split.Next() == 0x6E789E6AA1B965F4ull);
  CHECK(split.Next() == 0x06C45D188009454Full);

  Xoshiro256StarStar raw(std::array<uint64_t, 4>{1, 2, 3, 4});  // the reference code's state
  CHECK(raw.Next() == 11520ull);
  CHECK(raw.Next() == 0ull);
  CHECK(raw.Next() == 1509978240ull);
  CHECK(raw.Next() == 1215971899390074240ull);

  // The benchmark's stream: state = four SplitMix64 outputs of "SSME" (values from an independent
  // implementation of protocol 8.2 in Python).
  Xoshiro256StarStar stream(kStatisticsSeed);
  CHECK(stream.Next() == 0xE3AAC1CFB93BA7D1ull);
  CHECK(stream.Next() == 0xC1423910FF53AE58ull);
  CHECK(stream.Next() == 0x48DB5F584EF5345Full);
  CHECK(stream.Next() == 0x24B10AAC2ACA88DAull);
  CHECK(stream.Next() == 0xAAC477A3C96B1711ull);
}

TEST_CASE("Uniform indices are the high half of x * n") {
  Xoshiro256StarStar stream(kStatisticsSeed);
  std::vector<uint64_t> draws;
  for (int i = 0; i < 10; ++i) draws.push_back(stream.UniformIndex(10));
  CHECK(draws == std::vector<uint64_t>{8, 7, 2, 1, 6, 4, 1, 6, 1, 7});
  Xoshiro256StarStar again(kStatisticsSeed);
  std::vector<uint64_t> draws86;
  for (int i = 0; i < 10; ++i) draws86.push_back(again.UniformIndex(86));
  CHECK(draws86 == std::vector<uint64_t>{76, 64, 24, 12, 57, 40, 15, 55, 10, 61});
  // n = 2^64 - 1: floor(x (2^64 - 1) / 2^64) = x - 1 for x > 0 (checks the 128-bit product).
  Xoshiro256StarStar a(7), b(7);
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = b.Next();
    CHECK(a.UniformIndex(~uint64_t{0}) == (x == 0 ? 0 : x - 1));
  }
  Xoshiro256StarStar c(7);
  for (int i = 0; i < 1000; ++i) CHECK(c.UniformIndex(1) == 0);
}

TEST_CASE("Type 7 quantiles and the five-number spread") {
  const std::vector<double> four = {1, 2, 3, 4};
  CHECK(QuantileSorted(four, 0) == 1);
  CHECK(QuantileSorted(four, 0.25) == 1.75);  // R: quantile(1:4, 0.25)
  CHECK(QuantileSorted(four, 0.5) == 2.5);
  CHECK(QuantileSorted(four, 0.75) == 3.25);
  CHECK(QuantileSorted(four, 1) == 4);
  const std::vector<double> three = {1, 3, 10};
  CHECK(QuantileSorted(three, 0.25) == 2);
  CHECK(QuantileSorted(three, 0.75) == 6.5);
  CHECK(QuantileSorted({5.0}, 0.3) == 5);
  CHECK_THROWS(QuantileSorted({}, 0.5));

  const std::optional<Spread> spread = ComputeSpread({10, 1, 3});  // unsorted input
  REQUIRE(spread);
  CHECK(spread->count == 3);
  CHECK(spread->min == 1);
  CHECK(spread->q1 == 2);
  CHECK(spread->median == 3);
  CHECK(spread->q3 == 6.5);
  CHECK(spread->max == 10);
  CHECK_FALSE(ComputeSpread({}));
}

TEST_CASE("Bootstrap resamples: multiplicities of the stream's draws") {
  const std::vector<uint32_t> counts = BootstrapCounts(10, 3);
  REQUIRE(counts.size() == 30);
  // Resample 0 holds the draws 8, 7, 2, 1, 6, 4, 1, 6, 1, 7 (above).
  CHECK(std::vector<uint32_t>(counts.begin(), counts.begin() + 10) ==
        std::vector<uint32_t>{0, 3, 1, 0, 1, 0, 2, 2, 1, 0});
  for (int b = 0; b < 3; ++b) {
    CHECK(std::accumulate(counts.begin() + b * 10, counts.begin() + b * 10 + 10, 0u) == 10u);
  }
  CHECK(BootstrapCounts(10, 3) == counts);  // a fresh stream every time
  CHECK(BootstrapCounts(0, 5).empty());
}

TEST_CASE("Bootstrap of a mean: replicates follow the closed form") {
  // x = 0..39: the bootstrap distribution of the mean has mean 19.5 and standard deviation
  // sqrt(sigma^2 / n) with the plug-in variance sigma^2 = (n^2 - 1) / 12.
  const size_t n = 40;
  std::vector<double> x(n);
  std::iota(x.begin(), x.end(), 0.0);
  const std::vector<uint32_t> counts = BootstrapCounts(n, kBootstrapResamples);
  double sum = 0, sum2 = 0;
  std::vector<std::optional<double>> replicates;
  for (int b = 0; b < kBootstrapResamples; ++b) {
    double m = 0;
    for (size_t i = 0; i < n; ++i) m += counts[b * n + i] * x[i];
    m /= n;
    replicates.push_back(m);
    sum += m;
    sum2 += m * m;
  }
  const double mean = sum / kBootstrapResamples;
  const double sd = std::sqrt(sum2 / kBootstrapResamples - mean * mean);
  const double expected_sd = std::sqrt((n * n - 1) / 12.0 / n);  // 1.825
  CHECK(mean == Approx(19.5).margin(4 * expected_sd / std::sqrt(kBootstrapResamples)));
  CHECK(sd == Approx(expected_sd).epsilon(0.06));
  const std::optional<Interval> ci = PercentileInterval(replicates);
  REQUIRE(ci);
  CHECK(ci->lo == Approx(19.5 - 1.96 * expected_sd).margin(0.4));
  CHECK(ci->hi == Approx(19.5 + 1.96 * expected_sd).margin(0.4));

  // The same through BootstrapInterval.
  const std::optional<Interval> direct = BootstrapInterval(n, [&](const uint32_t* c) {
    double m = 0;
    for (size_t i = 0; i < n; ++i) m += c[i] * x[i];
    return std::optional<double>(m / n);
  });
  REQUIRE(direct);
  CHECK(direct->lo == ci->lo);
  CHECK(direct->hi == ci->hi);
}

TEST_CASE("Bootstrap intervals: constant data, undefined replicates, no units") {
  const std::optional<Interval> constant = BootstrapInterval(7, [](const uint32_t* c) {
    double sum = 0, used = 0;
    for (int i = 0; i < 7; ++i) {
      sum += c[i] * 2.5;
      used += c[i];
    }
    return std::optional<double>(sum / used);
  });
  REQUIRE(constant);
  CHECK(constant->lo == 2.5);
  CHECK(constant->hi == 2.5);
  // Unit 0 alone has a value: replicates that do not draw it are left out.
  const std::optional<Interval> sparse = BootstrapInterval(
      3, [](const uint32_t* c) { return c[0] > 0 ? std::optional<double>(1.0) : std::nullopt; });
  REQUIRE(sparse);
  CHECK(sparse->lo == 1);
  CHECK_FALSE(BootstrapInterval(3, [](const uint32_t*) { return std::optional<double>(); }));
  CHECK_FALSE(BootstrapInterval(0, [](const uint32_t*) { return std::optional<double>(1.0); }));
  CHECK_FALSE(PercentileInterval({}));
}

TEST_CASE("Sign-flip test: exact p-values by hand") {
  // +-1 +-2 +-3: only (+, +, +) and (-, -, -) reach |T| = 6.
  SignFlipTest t = PairedSignFlipTest({1, 2, 3});
  CHECK(t.exact);
  CHECK(t.count == 2);
  CHECK(t.total == 8);
  CHECK(t.p == 0.25);
  CHECK(t.mean == 2);
  // T = 2: the sums are 4, 2, 2, 0, 0, -2, -2, -4; six reach |T| = 2.
  t = PairedSignFlipTest({1, -1, 2});
  CHECK(t.count == 6);
  CHECK(t.p == 0.75);
  // T = 2: 3 +- 1 +- 1 +- 1 and -3 +- 1 +- 1 +- 1; all but the two sums 0 reach 2.
  t = PairedSignFlipTest({3, -1, -1, 1});
  CHECK(t.count == 14);
  CHECK(t.total == 16);
  CHECK(t.p == 0.875);
  // Identical entries: every pattern ties T = 0.
  t = PairedSignFlipTest({0, 0, 0, 0, 0});
  CHECK(t.p == 1);
  CHECK(t.count == 32);
  t = PairedSignFlipTest({});
  CHECK(t.p == 1);
  CHECK(t.total == 1);
  // Sixteen equal positive differences: 2 of 2^16 patterns.
  t = PairedSignFlipTest(std::vector<double>(16, 0.3));
  CHECK(t.exact);
  CHECK(t.count == 2);
  CHECK(t.total == 65536);
  CHECK(t.p == 2.0 / 65536);
  // Rounding does not split ties: 1.1 + 2.2 - 3.3 is 0, so all 16 sums have |T_m| >= |T| = 0.4;
  // without the tolerance two of them round below (14 / 16).
  t = PairedSignFlipTest({1.1, 2.2, -3.3, 0.4});
  CHECK(t.count == 16);
  CHECK(t.p == 1);
  // Symmetric in the sign of the data.
  CHECK(PairedSignFlipTest({-1, -2, -3}).p == 0.25);
}

TEST_CASE("Sign-flip test: Monte Carlo beyond 16 pairs agrees with enumeration") {
  std::vector<double> d;
  for (int i = 0; i < 20; ++i) d.push_back(0.15 + 0.5 * std::sin(1.7 * i));
  const SignFlipTest exact = PairedSignFlipTest(d, 20);  // 2^20 patterns
  REQUIRE(exact.exact);
  const SignFlipTest mc = PairedSignFlipTest(d);
  CHECK_FALSE(mc.exact);
  CHECK(mc.total == static_cast<uint64_t>(kMonteCarloSignFlips));
  CHECK(mc.p == static_cast<double>(1 + mc.count) / (1 + kMonteCarloSignFlips));
  const double se = std::sqrt(exact.p * (1 - exact.p) / kMonteCarloSignFlips);
  INFO("exact " << exact.p << " Monte Carlo " << mc.p);
  CHECK(exact.p > 0.01);
  CHECK(exact.p < 0.99);
  CHECK(std::abs(mc.p - exact.p) < 4 * se + 2e-4);
  // Deterministic: a fresh stream from the fixed seed.
  const SignFlipTest again = PairedSignFlipTest(d);
  CHECK(again.count == mc.count);
  // A clear shift: p at the Monte Carlo floor 1 / (1 + N).
  const SignFlipTest shifted = PairedSignFlipTest(std::vector<double>(40, 1.0));
  CHECK(shifted.p == 1.0 / (1 + kMonteCarloSignFlips));
}
