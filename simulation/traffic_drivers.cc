// The drivers of the reactive traffic drawn from its settings, and the overlap check of the
// traffic it drives (simulation/traffic_model.h).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "models/collision.h"
#include "simulation/traffic_model.h"

namespace merge {

TrafficDriver DrawTrafficDriver(const TrafficSettings& settings, double recorded_mean_speed,
                                std::uint64_t traffic_seed, int track_id) {
  std::seed_seq sequence{static_cast<std::uint32_t>(traffic_seed & 0xffffffffu),
                         static_cast<std::uint32_t>(traffic_seed >> 32),
                         static_cast<std::uint32_t>(track_id)};
  std::mt19937_64 rng(sequence);
  TrafficDriver driver;
  driver.desired_speed_factor = settings.desired_speed_factor.Sample(rng);
  const double tau = settings.time_headway.Sample(rng);
  const double politeness = settings.politeness.Sample(rng);
  driver.lane_change_duration = settings.lane_change_duration.Sample(rng);
  driver.yield_decel = settings.yield_decel.Sample(rng);
  driver.idm =
      settings.Idm(std::max(recorded_mean_speed, 1.0) * driver.desired_speed_factor, tau);
  driver.mobil.politeness = politeness;
  driver.mobil.b_safe = settings.b_safe;
  driver.mobil.threshold = settings.threshold;
  driver.mobil.bias = settings.keep_right_bias;
  driver.mobil.preferred_side =
      settings.keep_right_bias > 0.0 ? std::optional<Side>(Side::kRight) : std::nullopt;
  return driver;
}

TrafficDriver CalibratedTrafficDriver(const TrafficSettings& settings, const CalibratedDriver& fit,
                                      double recorded_mean_speed, std::uint64_t traffic_seed,
                                      int track_id, bool with_residual) {
  TrafficDriver driver = DrawTrafficDriver(settings, recorded_mean_speed, traffic_seed, track_id);
  driver.idm = fit.idm;
  driver.desired_speed_factor = fit.idm.v_des / std::max(recorded_mean_speed, 1.0);
  driver.calibrated = true;
  driver.reaction_delay = fit.reaction_delay;
  driver.plan = &fit.lane_changes;
  driver.residual = with_residual ? &fit : nullptr;
  return driver;
}

bool SamplesOverlap(const AgentSample& a, const AgentSample& b) {
  const double reach = 0.5 * (std::hypot(a.length, a.width) + std::hypot(b.length, b.width));
  const double dx = a.x - b.x, dy = a.y - b.y;
  if (dx * dx + dy * dy > reach * reach) return false;
  return BoxesOverlap(OrientedBox{Vec2(a.x, a.y), a.heading, a.length, a.width},
                      OrientedBox{Vec2(b.x, b.y), b.heading, b.length, b.width});
}

namespace {

// Pairs of overlapping vehicles in `agents`: with model_driven, those with at least one
// model-driven vehicle; otherwise those of two replayed ones. Sweeps the vehicles in order of x:
// two vehicles further apart in x than the sum of their half diagonals cannot overlap.
std::vector<std::pair<int, int>> OverlappingPairs(const std::vector<AgentSample>& agents,
                                                  bool model_driven) {
  std::vector<std::pair<int, int>> pairs;
  std::vector<std::size_t> order(agents.size());
  double max_reach = 0.0;
  for (std::size_t i = 0; i < agents.size(); ++i) {
    order[i] = i;
    max_reach = std::max(max_reach, 0.5 * std::hypot(agents[i].length, agents[i].width));
  }
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return agents[a].x < agents[b].x; });
  for (std::size_t u = 0; u < order.size(); ++u) {
    const AgentSample& a = agents[order[u]];
    const double ra = 0.5 * std::hypot(a.length, a.width);
    for (std::size_t w = u + 1; w < order.size(); ++w) {
      const AgentSample& b = agents[order[w]];
      if (b.x - a.x > ra + max_reach) break;
      if ((a.reactive || b.reactive) != model_driven) continue;
      if (SamplesOverlap(a, b)) {
        pairs.emplace_back(std::min(a.track_id, b.track_id), std::max(a.track_id, b.track_id));
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace

std::vector<std::pair<int, int>> OverlappingTrafficPairs(const std::vector<AgentSample>& agents) {
  return OverlappingPairs(agents, /*model_driven=*/true);
}

std::vector<std::pair<int, int>> OverlappingRecordedPairs(const std::vector<AgentSample>& agents) {
  return OverlappingPairs(agents, /*model_driven=*/false);
}

}  // namespace merge
