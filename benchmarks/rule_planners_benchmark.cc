// Planning time of the rule planners (planners/idm_mobil, planners/pdm_rules) on the hand-made
// on-ramp with the dense platoon of the conformance suite (tests/planners/
// planner_closed_loop_test.cc: 20-35 m gaps at 23 m/s over the whole target lane, about 20
// vehicles in sensing range). pdm_rules' requirement (issue 16): at most 10 ms per call.
//   BM_RulePlannerCall/<planner>   one call on a fixed observation, the ego on the merge lane
//                                  alongside the platoon (every proposal is rolled out)

#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

#include "planners/planner.h"
#include "planners/registry.h"
#include "tests/common/on_ramp.h"

namespace merge {
namespace {

using testing::Agent;

std::vector<Agent> DensePlatoon() {
  const double gaps[] = {22.0, 28.0, 35.0, 20.0, 31.0, 25.0, 33.0};
  std::vector<Agent> platoon;
  double p = 800.0 - 180.0;
  for (int i = 0; p > -100.0; ++i) {
    platoon.push_back(Agent{100 + i, 1, p, 23.0});
    p -= 4.5 + gaps[i % 7];
  }
  return platoon;
}

void BM_RulePlannerCall(benchmark::State& state, const std::string& type) {
  const Road road = testing::OnRamp();
  const std::unique_ptr<Planner> planner = CreatePlanner(type, yaml::RawNode{});
  ScenarioContext context;
  context.road = &road;
  context.target_lane = 1;
  context.control_period = 0.2;
  const Observation observation = testing::ObserveAt(road, 0.0, EgoState{120.0, 0.0, 22.0, 0},
                                                     EgoControl{}, DensePlatoon(), 0.2);
  double worst_ms = 0.0;
  for (auto _ : state) {
    planner->Reset(1, context);
    const PlanResult result = planner->Plan(observation, PlanningBudget{10.0});
    worst_ms = std::max(worst_ms, result.elapsed_ms);
    benchmark::DoNotOptimize(result.control);
  }
  state.counters["plan_ms_max"] = worst_ms;
  state.counters["budget_ms"] = 10.0;
}

BENCHMARK_CAPTURE(BM_RulePlannerCall, idm_mobil, std::string("idm_mobil"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RulePlannerCall, pdm_rules, std::string("pdm_rules"))
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace merge

BENCHMARK_MAIN();
