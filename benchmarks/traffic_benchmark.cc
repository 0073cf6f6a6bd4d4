// The reactive traffic model's cost (issue 9: a run of 500 steps with ~40 vehicles must stay well
// under 100 ms): 500 model steps of 40 vehicles on a straight two-lane road (the model alone), and
// whole closed-loop runs of the shipped scenarios with the recorded human as the ego in each
// traffic mode (replay is the baseline) and the dense scenario's traffic without an ego.
#include <benchmark/benchmark.h>

#include <memory>
#include <unordered_map>
#include <vector>

#include "scenarios/scenario.h"
#include "simulation/simulator.h"
#include "tests/common/shipped_scenarios.h"
#include "tests/common/straight_road.h"
#include "utilities/seeds.h"

namespace merge {
namespace {

// The shipped scenario i (1..3) with its drivers' calibration, loaded once.
const LoadedScenario& Scenario(int i) {
  static std::shared_ptr<const LoadedScenario> loaded[4];
  if (!loaded[i]) loaded[i] = testing::LoadShippedScenario(i);
  return *loaded[i];
}

// A straight two-lane road of 2 km; lane 0 at y = 0, lane 1 at y = 3.75, p = x.
Road StraightRoad() { return testing::StraightTwoLaneRoad(2000.0); }

// range(0) vehicles, half per lane, 900 m of road, 500 steps of 0.04 s (20 s), reactive.
void BM_TrafficModel500Steps(benchmark::State& state) {
  const Road road = StraightRoad();
  const int n = static_cast<int>(state.range(0));
  std::vector<AgentSample> recorded;
  std::unordered_map<int, double> mean_speeds;
  for (int i = 0; i < n; ++i) {
    AgentSample s;
    s.track_id = i;
    s.lane = i % 2;
    s.p = 10.0 + 900.0 * (i / 2) / std::max(1, n / 2);
    s.x = s.p;
    s.y = 3.75 * s.lane;
    s.vx = s.lane == 0 ? 24.0 : 29.0;
    s.length = i % 5 == 0 ? 10.0 : 4.5;
    s.width = 2.0;
    recorded.push_back(s);
    mean_speeds[i] = s.vx + (i % 3) - 1.0;  // some faster, some slower: lane changes happen
  }
  TrafficSettings settings;
  settings.mode = TrafficMode::kReactive;
  std::vector<AgentSample> agents;
  int changes = 0;
  for (auto _ : state) {
    TrafficModel model(road, 0.04, settings, 1, &mean_speeds);
    model.Start(recorded, nullptr, &agents);
    for (int k = 0; k < 500; ++k) model.Step(recorded, nullptr, &agents);
    changes = model.lane_changes_started();
    benchmark::DoNotOptimize(agents.data());
  }
  state.counters["lane_changes"] = changes;
  state.counters["vehicles_at_end"] = static_cast<double>(agents.size());
}
BENCHMARK(BM_TrafficModel500Steps)->Arg(20)->Arg(40)->Arg(80)->Unit(benchmark::kMillisecond);

// range(0): scenario 1..3; range(1): 0 replay, 1 reactive, 2 hybrid; range(2): 1 without ego.
void BM_RunClosedLoop(benchmark::State& state) {
  const LoadedScenario& scenario = Scenario(static_cast<int>(state.range(0)));
  SimulationSettings settings;
  settings.traffic.mode = state.range(1) == 0   ? TrafficMode::kReplay
                          : state.range(1) == 1 ? TrafficMode::kReactive
                                                : TrafficMode::kHybrid;
  settings.replay_recorded_ego = state.range(2) == 0;
  settings.ego_absent = state.range(2) == 1;
  settings.traffic_seed = TrafficSeed(1, scenario.spec().name, 0);
  std::size_t steps = 0, vehicles = 0;
  for (auto _ : state) {
    const SimulationTrace trace = RunClosedLoop(scenario, settings, Controller(), 1);
    steps = trace.others.size();
    vehicles = 0;
    for (const auto& frame : trace.others) vehicles = std::max(vehicles, frame.size());
    benchmark::DoNotOptimize(trace.others.back().data());
  }
  state.counters["steps"] = static_cast<double>(steps);
  state.counters["max_vehicles"] = static_cast<double>(vehicles);
}
BENCHMARK(BM_RunClosedLoop)
    ->ArgNames({"scenario", "mode", "no_ego"})
    ->Args({2, 0, 0})
    ->Args({2, 1, 0})
    ->Args({2, 2, 0})
    ->Args({2, 1, 1})
    ->Args({1, 1, 0})
    ->Args({3, 1, 0})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace merge

BENCHMARK_MAIN();
