#include "metrics/statistics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ssme {
namespace {

uint64_t RotateLeft(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

// High 64 bits of the 128-bit product a * b, from 32-bit halves (no compiler extension).
uint64_t MultiplyHigh(uint64_t a, uint64_t b) {
  const uint64_t a_lo = a & 0xFFFFFFFFu, a_hi = a >> 32;
  const uint64_t b_lo = b & 0xFFFFFFFFu, b_hi = b >> 32;
  const uint64_t lo_lo = a_lo * b_lo, hi_lo = a_hi * b_lo, lo_hi = a_lo * b_hi, hi_hi = a_hi * b_hi;
  const uint64_t cross = (lo_lo >> 32) + (hi_lo & 0xFFFFFFFFu) + lo_hi;
  return hi_hi + (hi_lo >> 32) + (cross >> 32);
}

}  // namespace

uint64_t SplitMix64::Next() {
  uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Xoshiro256StarStar::Xoshiro256StarStar(uint64_t seed) {
  SplitMix64 init(seed);
  for (uint64_t& word : s_) word = init.Next();
}

Xoshiro256StarStar::Xoshiro256StarStar(const std::array<uint64_t, 4>& state) {
  for (int i = 0; i < 4; ++i) s_[i] = state[i];
}

uint64_t Xoshiro256StarStar::Next() {
  const uint64_t result = RotateLeft(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = RotateLeft(s_[3], 45);
  return result;
}

uint64_t Xoshiro256StarStar::UniformIndex(uint64_t n) {
  if (n == 0) throw std::invalid_argument("UniformIndex: n must be at least 1");
  return MultiplyHigh(Next(), n);
}

double QuantileSorted(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) throw std::invalid_argument("QuantileSorted: no values");
  if (!(p >= 0 && p <= 1)) throw std::invalid_argument("QuantileSorted: p must be in [0, 1]");
  const double h = (sorted.size() - 1) * p;
  const size_t lo = static_cast<size_t>(std::floor(h));
  if (lo + 1 >= sorted.size()) return sorted.back();
  const double fraction = h - lo;
  return sorted[lo] + fraction * (sorted[lo + 1] - sorted[lo]);
}

std::optional<Spread> ComputeSpread(std::vector<double> values) {
  if (values.empty()) return std::nullopt;
  std::sort(values.begin(), values.end());
  Spread spread;
  spread.count = values.size();
  spread.min = values.front();
  spread.q1 = QuantileSorted(values, 0.25);
  spread.median = QuantileSorted(values, 0.5);
  spread.q3 = QuantileSorted(values, 0.75);
  spread.max = values.back();
  return spread;
}

std::vector<uint32_t> BootstrapCounts(size_t n, int resamples, uint64_t seed) {
  if (resamples < 1) throw std::invalid_argument("BootstrapCounts: resamples must be >= 1");
  std::vector<uint32_t> counts(n * static_cast<size_t>(resamples), 0);
  if (n == 0) return counts;
  Xoshiro256StarStar stream(seed);
  for (size_t b = 0; b < static_cast<size_t>(resamples); ++b) {
    uint32_t* row = counts.data() + b * n;
    for (size_t draw = 0; draw < n; ++draw) ++row[stream.UniformIndex(n)];
  }
  return counts;
}

std::optional<Interval> PercentileInterval(const std::vector<std::optional<double>>& replicates,
                                           double level) {
  std::vector<double> defined;
  defined.reserve(replicates.size());
  for (const std::optional<double>& value : replicates) {
    if (value) defined.push_back(*value);
  }
  if (defined.empty()) return std::nullopt;
  std::sort(defined.begin(), defined.end());
  return Interval{QuantileSorted(defined, (1 - level) / 2),
                  QuantileSorted(defined, (1 + level) / 2)};
}

std::optional<Interval> BootstrapInterval(
    size_t n, const std::function<std::optional<double>(const uint32_t* counts)>& statistic,
    int resamples, uint64_t seed) {
  if (n == 0) return std::nullopt;
  const std::vector<uint32_t> counts = BootstrapCounts(n, resamples, seed);
  std::vector<std::optional<double>> replicates(resamples);
  for (size_t b = 0; b < static_cast<size_t>(resamples); ++b) {
    replicates[b] = statistic(counts.data() + b * n);
  }
  return PercentileInterval(replicates);
}

SignFlipTest PairedSignFlipTest(const std::vector<double>& differences, int max_exact, int samples,
                                uint64_t seed) {
  if (max_exact > 62) throw std::invalid_argument("PairedSignFlipTest: max_exact above 62");
  if (samples < 1) throw std::invalid_argument("PairedSignFlipTest: samples must be >= 1");
  SignFlipTest test;
  const size_t n = differences.size();
  test.pairs = n;
  double observed = 0, magnitude = 0;
  for (double d : differences) {
    observed += d;
    magnitude += std::abs(d);
  }
  test.mean = n > 0 ? observed / n : 0.0;
  const double threshold = std::abs(observed) - 1e-12 * magnitude;
  auto flipped_sum = [&](auto negated) {
    double sum = 0;
    for (size_t s = 0; s < n; ++s) sum += negated(s) ? -differences[s] : differences[s];
    return sum;
  };
  if (n <= static_cast<size_t>(std::max(max_exact, 0))) {
    test.exact = true;
    test.total = uint64_t{1} << n;
    for (uint64_t m = 0; m < test.total; ++m) {
      const double sum = flipped_sum([m](size_t s) { return ((m >> s) & 1) != 0; });
      if (std::abs(sum) >= threshold) ++test.count;
    }
    test.p = static_cast<double>(test.count) / static_cast<double>(test.total);
    return test;
  }
  test.exact = false;
  test.total = static_cast<uint64_t>(samples);
  Xoshiro256StarStar stream(seed);
  std::vector<uint64_t> words((n + 63) / 64);
  for (int j = 0; j < samples; ++j) {
    for (uint64_t& word : words) word = stream.Next();
    const double sum =
        flipped_sum([&words](size_t s) { return ((words[s / 64] >> (s % 64)) & 1) != 0; });
    if (std::abs(sum) >= threshold) ++test.count;
  }
  test.p = static_cast<double>(1 + test.count) / static_cast<double>(1 + test.total);
  return test;
}

}  // namespace ssme
