#pragma once
// Seed derivation for paired, reproducible experiments. Every random stream of a run is seeded
// from std::seed_seq{experiment seed, stream name, scenario, run[, planner]} so that
//  - the observation noise (and reactive traffic) of run k of a scenario depends on
//    (experiment seed, scenario, k) alone: every planner sees the same noise (paired design);
//  - a planner's own stream also takes the planner's name.
// Names are hashed with 64-bit FNV-1a, which is stable across compilers and platforms
// (std::hash is not).

#include <cstdint>
#include <string_view>

namespace merge {

/// 64-bit FNV-1a of the bytes of `text`.
std::uint64_t StableHash(std::string_view text);
/// FNV-1a's offset basis: StableHash(text) == StableHashAppend(kStableHashStart, text).
inline constexpr std::uint64_t kStableHashStart = 14695981039346656037ull;
/// FNV-1a continued from `hash` over `text`: the hash of a long input, chunk by chunk.
std::uint64_t StableHashAppend(std::uint64_t hash, std::string_view text);

/// The observation-noise stream of run `run` of `scenario`.
std::uint64_t ObservationSeed(std::uint64_t experiment_seed, std::string_view scenario, int run);
/// The traffic-model stream (driver parameters of reactive agents) of run `run` of `scenario`.
std::uint64_t TrafficSeed(std::uint64_t experiment_seed, std::string_view scenario, int run);
/// The planner's own stream for run `run` of `scenario`.
std::uint64_t PlannerSeed(std::uint64_t experiment_seed, std::string_view planner,
                          std::string_view scenario, int run);

}  // namespace merge
