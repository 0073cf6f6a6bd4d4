#pragma once
// Interval estimates and a paired test for the result tables: Wilson score intervals for rates,
// percentile-bootstrap intervals for means and mean differences, and the Wilcoxon signed-rank
// test for paired differences. Descriptive statistics (mean, sd, percentiles) are the shared
// ones of metrics/statistics.h. Every resampling is seeded: the same runs.csv gives the same
// tables, on any machine (the generator is std::mt19937_64, whose output the standard fixes,
// and indices are drawn from it without a library distribution).

#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace merge {

/// A two-sided confidence interval; NaN bounds when it is not defined (no data).
struct Interval {
  double low = std::numeric_limits<double>::quiet_NaN();
  double high = std::numeric_limits<double>::quiet_NaN();
};

/// z of a two-sided 95 % interval (the 0.975 quantile of the standard normal).
inline constexpr double kZ95 = 1.959963984540054;

/// Wilson score interval (Wilson 1927) for `successes` of `trials` at two-sided confidence given
/// by z (default 95 %). NaN bounds for trials == 0. Throws std::invalid_argument unless
/// 0 <= successes <= trials.
Interval WilsonInterval(int successes, int trials, double z = kZ95);

/// An index in [0, n) drawn without bias from the raw 64-bit output of `generator` (rejection
/// of the top remainder), the same on any machine. n > 0.
std::uint64_t UniformIndex(std::mt19937_64& generator, std::uint64_t n);

/// Percentile bootstrap interval (Efron & Tibshirani 1993, ch. 13) of the mean of `values`:
/// `resamples` resamples of size n drawn with replacement from a generator seeded with `seed`,
/// the (1 - confidence) / 2 and (1 + confidence) / 2 quantiles (type 7) of their means.
/// One value gives [v, v]; none gives NaN bounds.
Interval BootstrapMeanInterval(const std::vector<double>& values, std::uint64_t seed,
                               int resamples = 2000, double confidence = 0.95);

/// Two-sided p-value of the Wilcoxon signed-rank test (Wilcoxon 1945) that the paired
/// differences are symmetric about 0. Zero differences are dropped (Wilcoxon's method), tied
/// absolute values get average ranks. With at most 50 non-zero differences the p-value is exact
/// (the permutation distribution of W+ given the ranks, so also exact with ties); above, the
/// normal approximation with tie and continuity correction. 1 if every difference is 0; NaN if
/// there are no differences.
double WilcoxonSignedRankP(const std::vector<double>& differences);

}  // namespace merge
