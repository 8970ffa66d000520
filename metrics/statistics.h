#pragma once

// Statistics over sequences (protocol 8): quantiles, a portable pseudo-random stream, bootstrap
// resampling with percentile intervals and the paired sign-flip permutation test. Numbers only;
// what is resampled (an entry's sequences, paired differences) is the caller's (benchmark/).
//
// Every random draw comes from one fully specified stream, so the numbers are the same on every
// platform, compiler and thread count (std::uniform_int_distribution is implementation-defined
// and is not used):
//   * SplitMix64: z = (state += 0x9E3779B97F4A7C15); z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9;
//     z = (z ^ (z >> 27)) * 0x94D049BB133111EB; output z ^ (z >> 31) (all mod 2^64).
//   * xoshiro256** 1.0: state s[0..3] = the first four SplitMix64 outputs of the seed; output
//     rotl(s1 * 5, 7) * 9, then t = s1 << 17, s2 ^= s0, s3 ^= s1, s1 ^= s2, s0 ^= s3, s2 ^= t,
//     s3 = rotl(s3, 45).
//   * Uniform index in [0, n): the high 64 bits of the 128-bit product x * n of the next output x
//     (floor(x n / 2^64); bias below n / 2^64, nothing for any n a benchmark has).
// Each resampling or permutation test starts a fresh stream from kStatisticsSeed.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace ssme {

// The fixed seed of every stream: the ASCII bytes "SSME" (0x53534D45).
inline constexpr uint64_t kStatisticsSeed = 0x53534D45;
// Bootstrap resamples per interval (protocol 8.2).
inline constexpr int kBootstrapResamples = 2000;
// Two-sided confidence level of the intervals and significance level 1 - level of the tests.
inline constexpr double kConfidenceLevel = 0.95;
// Sign-flip test: exact enumeration of the 2^n sign patterns up to this n, else Monte Carlo.
inline constexpr int kExactSignFlipMaxPairs = 16;
inline constexpr int kMonteCarloSignFlips = 9999;

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t Next();

 private:
  uint64_t state_;
};

class Xoshiro256StarStar {
 public:
  explicit Xoshiro256StarStar(uint64_t seed);
  // The raw state (tests: the generator's published output for s = {1, 2, 3, 4}).
  explicit Xoshiro256StarStar(const std::array<uint64_t, 4>& state);
  uint64_t Next();
  // floor(Next() * n / 2^64): an index in [0, n); n >= 1.
  uint64_t UniformIndex(uint64_t n);

 private:
  uint64_t s_[4];
};

// Quantile of sorted values by linear interpolation between order statistics (Hyndman and Fan
// type 7, R's default): h = (n - 1) p, Q = x[floor h] + (h - floor h) (x[floor h + 1] - x[floor h])
// with 0-based x. `sorted` must be non-empty and ascending; p in [0, 1].
double QuantileSorted(const std::vector<double>& sorted, double p);

// Five-number summary of values (type 7 quartiles); null for no values.
struct Spread {
  size_t count = 0;
  double min = 0, q1 = 0, median = 0, q3 = 0, max = 0;
};
std::optional<Spread> ComputeSpread(std::vector<double> values);

struct Interval {
  double lo = 0, hi = 0;
};

// The bootstrap resamples of n units: resample b (0-based) is the multiset of the draws
// b n .. b n + n - 1 of a fresh stream, each draw a uniform index in [0, n). Returned as
// multiplicities: counts[b * n + i] = how often unit i was drawn in resample b.
std::vector<uint32_t> BootstrapCounts(size_t n, int resamples = kBootstrapResamples,
                                      uint64_t seed = kStatisticsSeed);

// Percentile interval of bootstrap replicate values: the type 7 quantiles (1 - level) / 2 and
// (1 + level) / 2 of the defined replicates (a replicate without a value is left out). Null when
// no replicate is defined.
std::optional<Interval> PercentileInterval(const std::vector<std::optional<double>>& replicates,
                                           double level = kConfidenceLevel);

// Bootstrap interval of statistic(counts) over `n` units: the statistic receives the
// multiplicities of one resample (n values) and returns its value or null.
std::optional<Interval> BootstrapInterval(
    size_t n, const std::function<std::optional<double>(const uint32_t* counts)>& statistic,
    int resamples = kBootstrapResamples, uint64_t seed = kStatisticsSeed);

// The paired sign-flip permutation test of H0 "the differences d_s are symmetric about 0",
// statistic T = sum_s d_s (equivalently their mean), two-sided. n <= max_exact: every sign pattern
// m in [0, 2^n) (d_s negated where bit s of m is set), p = #{|T_m| >= |T|} / 2^n exactly (the
// identity pattern included). Otherwise `samples` random patterns from a fresh stream (pattern j
// takes ceil(n / 64) outputs; d_s is negated where bit s mod 64 of output s div 64 is set),
// p = (1 + #{|T_j| >= |T|}) / (1 + samples). |T_m| >= |T| is tested with a tolerance of
// 1e-12 sum_s |d_s|, so that rounding does not split ties. T_m sums in index order.
struct SignFlipTest {
  size_t pairs = 0;
  double mean = 0;  // T / n
  double p = 1;
  bool exact = true;
  uint64_t count = 0;  // patterns with |T_m| >= |T| (Monte Carlo: among the random ones)
  uint64_t total = 0;  // 2^n, or the number of random patterns
};
SignFlipTest PairedSignFlipTest(const std::vector<double>& differences,
                                int max_exact = kExactSignFlipMaxPairs,
                                int samples = kMonteCarloSignFlips,
                                uint64_t seed = kStatisticsSeed);

}  // namespace ssme
