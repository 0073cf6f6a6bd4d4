// Planning time of the rule planners (planners/idm_mobil, planners/pdm_rules) on the hand-made
// on-ramp with the dense platoon of the conformance suite (tests/planners/
// planner_closed_loop_test.cc: 20-35 m gaps at 23 m/s over the whole target lane, about 20
// vehicles in sensing range). pdm_rules' requirement (issue 16): at most 10 ms per call.
//   BM_RulePlannerCall/<planner>   one call on a fixed observation, the ego on the merge lane
//                                  alongside the platoon (every proposal is rolled out)
//   BM_RulePlannerRun/<planner>/scenario:S/mode:M   a whole closed-loop run of the shipped
//                                  scenario S with the planner as the ego, in replayed (M = 0) or
//                                  reactive traffic with calibrated drivers (M = 1). Issue 33's
//                                  requirement: a reactive run at most 1.5x a replayed one.

#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

#include "planners/planner.h"
#include "planners/registry.h"
#include "scenarios/scenario.h"
#include "simulation/simulator.h"
#include "tests/common/on_ramp.h"
#include "tests/common/shipped_scenarios.h"
#include "utilities/seeds.h"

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

// The shipped scenario i (1..3) with its drivers' calibration, loaded once.
const LoadedScenario& ShippedScenario(int i) {
  static std::shared_ptr<const LoadedScenario> loaded[4];
  if (!loaded[i]) loaded[i] = testing::LoadShippedScenario(i);
  return *loaded[i];
}

// range(0): scenario; range(1): 0 replay, 1 reactive. The planner at the period of the suite's
// configs (idm_mobil 0.1 s, pdm_rules 0.2 s), a fresh one per run as the runner makes it.
void BM_RulePlannerRun(benchmark::State& state, const std::string& type, double period_s) {
  const LoadedScenario& scenario = ShippedScenario(static_cast<int>(state.range(0)));
  SimulationSettings settings;
  settings.control_period = period_s;
  settings.traffic.mode = state.range(1) == 0 ? TrafficMode::kReplay : TrafficMode::kReactive;
  settings.traffic_seed = TrafficSeed(1, scenario.spec().name, 0);
  double plan_ms = 0.0;
  int calls = 0;
  for (auto _ : state) {
    const std::unique_ptr<Planner> planner = CreatePlanner(type, yaml::RawNode{});
    ScenarioContext context{
        scenario.spec().name, &scenario.road(),      scenario.target_lane(), period_s,
        settings.limits,      scenario.ego_length(), scenario.ego_width(),   100.0};
    planner->Reset(1, context);
    const Controller controller = [&planner](const Observation& observation) {
      const PlanResult result = planner->Plan(observation, PlanningBudget{100.0});
      ControlDecision decision;
      decision.control = result.control;
      decision.record.plan_ms = result.elapsed_ms;
      return decision;
    };
    const SimulationTrace trace = RunClosedLoop(scenario, settings, controller, 1);
    plan_ms = 0.0;
    for (const PlanCall& call : trace.plan_calls) plan_ms += call.plan_ms;
    calls = static_cast<int>(trace.plan_calls.size());
    benchmark::DoNotOptimize(trace.ego.back());
  }
  state.counters["plan_ms_total"] = plan_ms;
  state.counters["calls"] = calls;
}

BENCHMARK_CAPTURE(BM_RulePlannerRun, idm_mobil, std::string("idm_mobil"), 0.1)
    ->ArgNames({"scenario", "mode"})
    ->ArgsProduct({{1, 2, 3}, {0, 1}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RulePlannerRun, pdm_rules, std::string("pdm_rules"), 0.2)
    ->ArgNames({"scenario", "mode"})
    ->ArgsProduct({{1, 2, 3}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace merge

BENCHMARK_MAIN();
