#include "utilities/sampling.h"

#include <algorithm>
#include <cmath>

namespace merge::sampling {

std::mt19937_64 AttemptGenerator(std::uint64_t seed, int recording_id, int attempt) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed & 0xffffffffu),
                    static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(recording_id), static_cast<std::uint32_t>(attempt)};
  return std::mt19937_64(seq);
}

double Uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}

double Normal(std::mt19937_64& rng, double mean, double sd) {
  // Box-Muller; 1 - U keeps the logarithm's argument in (0, 1].
  const double u1 = 1.0 - Uniform01(rng);
  const double u2 = Uniform01(rng);
  return mean + sd * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

double ClampedNormal(std::mt19937_64& rng, double mean, double sd, double lo, double hi) {
  return std::clamp(Normal(rng, mean, sd), lo, hi);
}

double MinimumJerkBlend(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

double MinimumJerkBlendSlope(double u) {
  if (u <= 0.0 || u >= 1.0) return 0.0;
  return 30.0 * u * u * (1.0 - u) * (1.0 - u);
}

}  // namespace merge::sampling

namespace merge {

double ClampedNormalDistribution::Sample(std::mt19937_64& rng) const {
  return sampling::ClampedNormal(rng, mean, sd, min, max);
}

bool ClampedNormalDistribution::IsValid(std::string* error) const {
  auto fail = [error](const char* message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (!std::isfinite(mean) || !std::isfinite(sd) || !std::isfinite(min) || !std::isfinite(max)) {
    return fail("mean, sd, min and max must be finite");
  }
  if (sd < 0.0) return fail("sd must be >= 0");
  if (!(min <= mean && mean <= max)) return fail("min <= mean <= max must hold");
  return true;
}

}  // namespace merge
