#pragma once
// Portable random sampling (the synthetic ExiD generator, the reactive traffic's drivers): every
// sampler uses only the bits of a std::mt19937_64 passed in (no std::*_distribution, whose output
// differs between standard libraries), so the same seed writes the same recordings with every
// compiler.

#include <cstdint>
#include <random>
#include <string>

#include "utilities/yaml_fields.h"

namespace merge::sampling {

inline constexpr double kPi = 3.14159265358979323846;

/// The generator of attempt `attempt` at recording `recording_id`, seeded from
/// std::seed_seq{seed & 0xffffffff, seed >> 32, recording_id, attempt}: the paper's and the
/// suite's recordings draw every random number from one of these.
std::mt19937_64 AttemptGenerator(std::uint64_t seed, int recording_id, int attempt);

/// Uniform in [0, 1) from the top 53 bits of one draw.
double Uniform01(std::mt19937_64& rng);
/// Uniform in [lo, hi).
double Uniform(std::mt19937_64& rng, double lo, double hi);
/// Normal(mean, sd) by Box-Muller (two draws per sample).
double Normal(std::mt19937_64& rng, double mean, double sd);
/// Normal(mean, sd) clamped to [lo, hi].
double ClampedNormal(std::mt19937_64& rng, double mean, double sd, double lo, double hi);

/// Minimum-jerk (quintic) blend 10u^3 - 15u^4 + 6u^5 for u in [0, 1] (clamped outside): zero
/// velocity and acceleration at both ends. The lateral profile of every lane change and the
/// shape of every ramp.
double MinimumJerkBlend(double u);
/// d/du of MinimumJerkBlend (0 outside (0, 1)).
double MinimumJerkBlendSlope(double u);

}  // namespace merge::sampling

namespace merge {

/// A normal distribution clamped to [min, max] (a draw outside is moved onto the bound). Sampled
/// portably (Box-Muller on the generator's bits, sampling::ClampedNormal), so the same seed gives
/// the same drivers with every standard library.
struct ClampedNormalDistribution {
  double mean = 0.0;
  double sd = 0.0;   ///< >= 0; 0 always gives mean
  double min = 0.0;  ///< <= mean
  double max = 0.0;  ///< >= mean

  double Sample(std::mt19937_64& rng) const;
  /// Finite values, sd >= 0, min <= mean <= max; else false with *error naming the field.
  bool IsValid(std::string* error = nullptr) const;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("mean", &mean);
    a->Visit("sd", &sd, yaml::NonNegative());
    a->Visit("min", &min);
    a->Visit("max", &max);
  }
};

}  // namespace merge
