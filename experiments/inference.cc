#include "experiments/inference.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

#include "metrics/statistics.h"

namespace merge {

Interval WilsonInterval(int successes, int trials, double z) {
  if (successes < 0 || successes > trials) {
    throw std::invalid_argument("WilsonInterval: need 0 <= successes <= trials");
  }
  if (trials == 0) return {};
  const double n = trials;
  const double p = successes / n;
  const double z2 = z * z;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = z / (1 + z2 / n) * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

std::uint64_t UniformIndex(std::mt19937_64& generator, std::uint64_t n) {
  const std::uint64_t limit =
      std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % n;
  std::uint64_t draw = generator();
  while (draw >= limit) draw = generator();
  return draw % n;
}

Interval BootstrapMeanInterval(const std::vector<double>& values, std::uint64_t seed,
                               int resamples, double confidence) {
  if (values.empty()) return {};
  if (values.size() == 1) return {values[0], values[0]};
  std::mt19937_64 generator(seed);
  const std::uint64_t n = values.size();
  std::vector<double> means(static_cast<std::size_t>(resamples));
  for (double& mean : means) {
    double sum = 0.0;
    for (std::uint64_t i = 0; i < n; ++i) sum += values[UniformIndex(generator, n)];
    mean = sum / static_cast<double>(n);
  }
  const double tail = (1.0 - confidence) / 2.0;
  return {Percentile(means, tail), Percentile(means, 1.0 - tail)};
}

double WilcoxonSignedRankP(const std::vector<double>& differences) {
  if (differences.empty()) return NAN;
  std::vector<double> d;
  for (const double x : differences) {
    if (x != 0.0 && !std::isnan(x)) d.push_back(x);
  }
  if (d.empty()) return 1.0;
  const std::size_t n = d.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return std::fabs(d[a]) < std::fabs(d[b]); });
  // Doubled average ranks are integers: 2 * (i + j + 2) / 2 for a tie block [i, j] (0-based).
  std::vector<long> rank2(n);
  double tie_term = 0.0;  // sum over tie blocks of t^3 - t
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && std::fabs(d[order[j + 1]]) == std::fabs(d[order[i]])) ++j;
    const long doubled = static_cast<long>(i + j + 2);  // 2 * average of ranks i+1 .. j+1
    for (std::size_t k = i; k <= j; ++k) rank2[order[k]] = doubled;
    const double t = static_cast<double>(j - i + 1);
    tie_term += t * t * t - t;
    i = j + 1;
  }
  long w2 = 0;  // 2 W+
  long total2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    total2 += rank2[i];
    if (d[i] > 0) w2 += rank2[i];
  }
  if (n <= 50) {
    // Exact: count the sign assignments by their doubled positive rank sum.
    std::vector<double> count(static_cast<std::size_t>(total2) + 1, 0.0);
    count[0] = 1.0;
    long reach = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (long s = reach; s >= 0; --s) {
        if (count[s] != 0.0) count[s + rank2[i]] += count[s];
      }
      reach += rank2[i];
    }
    const double all = std::ldexp(1.0, static_cast<int>(n));
    double lower = 0.0, upper = 0.0;
    for (long s = 0; s <= total2; ++s) {
      if (s <= w2) lower += count[s];
      if (s >= w2) upper += count[s];
    }
    return std::min(1.0, 2.0 * std::min(lower, upper) / all);
  }
  const double nn = static_cast<double>(n);
  const double mean = nn * (nn + 1) / 4.0;
  const double variance = nn * (nn + 1) * (2 * nn + 1) / 24.0 - tie_term / 48.0;
  if (variance <= 0) return 1.0;
  const double w = w2 / 2.0;
  const double deviation = std::max(0.0, std::fabs(w - mean) - 0.5);
  return std::min(1.0, std::erfc(deviation / std::sqrt(variance) / std::sqrt(2.0)));
}

}  // namespace merge
