#include "utilities/seeds.h"

#include <array>
#include <random>

namespace merge {
namespace {

std::uint64_t Derive(std::uint64_t experiment_seed, std::string_view stream,
                     std::uint64_t scenario_hash, std::uint64_t run, std::uint64_t extra) {
  auto low = [](std::uint64_t v) { return static_cast<std::uint32_t>(v & 0xffffffffu); };
  auto high = [](std::uint64_t v) { return static_cast<std::uint32_t>(v >> 32); };
  const std::uint64_t stream_hash = StableHash(stream);
  std::seed_seq sequence{low(experiment_seed), high(experiment_seed), low(stream_hash),
                         high(stream_hash),     low(scenario_hash),   high(scenario_hash),
                         low(run),              high(run),            low(extra),
                         high(extra)};
  std::array<std::uint32_t, 2> words{};
  sequence.generate(words.begin(), words.end());
  return (static_cast<std::uint64_t>(words[0]) << 32) | words[1];
}

}  // namespace

std::uint64_t StableHash(std::string_view text) { return StableHashAppend(kStableHashStart, text); }

std::uint64_t StableHashAppend(std::uint64_t hash, std::string_view text) {
  for (const char c : text) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ull;
  }
  return hash;
}

std::uint64_t ObservationSeed(std::uint64_t experiment_seed, std::string_view scenario, int run) {
  return Derive(experiment_seed, "observation", StableHash(scenario),
                static_cast<std::uint64_t>(run), 0);
}

std::uint64_t TrafficSeed(std::uint64_t experiment_seed, std::string_view scenario, int run) {
  return Derive(experiment_seed, "traffic", StableHash(scenario), static_cast<std::uint64_t>(run),
                0);
}

std::uint64_t PlannerSeed(std::uint64_t experiment_seed, std::string_view planner,
                          std::string_view scenario, int run) {
  return Derive(experiment_seed, "planner", StableHash(scenario), static_cast<std::uint64_t>(run),
                StableHash(planner));
}

}  // namespace merge
