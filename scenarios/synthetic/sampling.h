#pragma once
// Portable random sampling for the synthetic ExiD generator: every sampler uses only the bits of a
// std::mt19937_64 passed in (no std::*_distribution, whose output differs between standard
// libraries), so the same seed writes the same recordings with every compiler.

#include <cstdint>
#include <random>

namespace merge::synthetic {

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

}  // namespace merge::synthetic
