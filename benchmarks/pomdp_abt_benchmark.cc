// Google Benchmark of the "pomdp_abt" planner at the paper's Table 1 parameters
// (n_ep = 10,000, N = 10, n_par = 1,000), on each shipped scenario's initial belief:
//  - BM_PlanningStep: one planning call on the scenario's first observation (belief from the
//    measurement + n_ep episodes), the planner Reset outside the timing;
//  - BM_BareModelSteps: n_ep x N model steps (transition + reward + observation, no tree) in
//    chains of N from root particles with uniformly random actions.
// BM_PlanningStep also reports, measured once at setup: bare_ms (n_ep x N bare steps),
// ratio = plan time / bare_ms (the figure), model_steps (steps the plan really ran: its
// episodes end after the first untried action, TAPIR's UCB search), and overhead = plan time /
// the bare time of that many steps (the tree's own cost per model step).
// Run from a Release build: build/benchmarks/pomdp_abt_benchmark

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "planners/pomdp_abt/pomdp_abt_planner.h"
#include "scenarios/scenario.h"
#include "simulation/simulator.h"

namespace merge {
namespace {

struct Fixture {
  std::shared_ptr<const LoadedScenario> scenario;
  Observation first;  // the simulator's first observation (seed 1)
  ScenarioContext context;
};

const Fixture& Scenario(int index) {
  static std::vector<std::unique_ptr<Fixture>> cache(3);
  std::unique_ptr<Fixture>& slot = cache.at(static_cast<std::size_t>(index));
  if (!slot) {
    slot = std::make_unique<Fixture>();
    const std::string file = std::string(MERGE_SOURCE_DIR) + "/configs/scenarios/scenario" +
                             std::to_string(index + 1) + ".yaml";
    slot->scenario = LoadedScenario::Load(LoadScenario(file));
    SimulationSettings settings;  // the paper's period, noise and limits
    // Capture the first observation; an error record ends the run at once.
    Fixture* fixture = slot.get();
    RunClosedLoop(
        *slot->scenario, settings,
        [fixture](const Observation& observation) {
          fixture->first = observation;
          ControlDecision decision;
          decision.record.status = PlanCallStatus::kError;
          decision.record.message = "captured";
          return decision;
        },
        1);
    slot->context = ScenarioContext{
        slot->scenario->spec().name, &slot->scenario->road(), slot->scenario->target_lane(),
        settings.control_period,     settings.limits,         slot->scenario->ego_length(),
        slot->scenario->ego_width()};
  }
  return *slot;
}

// n_ep chains of N steps from root particles of the planner's current belief [ms].
double BareModelMs(PomdpAbtPlanner& planner, std::int64_t steps, int depth) {
  MergingModel& model = *planner.model();
  abt::Rng rng(123);
  MergingModel::State state, next;
  MergingModel::Observation z;
  double reward = 0.0;
  const auto start = std::chrono::steady_clock::now();
  for (std::int64_t done = 0; done < steps;) {
    model.SampleInitialState(rng, state);
    state.time = model.root_time();
    for (int k = 0; k < depth && done < steps; ++k, ++done) {
      const int action =
          static_cast<int>(rng.UniformInt(static_cast<std::uint32_t>(model.NumActions())));
      reward += model.Step(state, action, rng, next, z).reward;
      std::swap(state, next);
    }
  }
  benchmark::DoNotOptimize(reward);
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

double MedianOf3(PomdpAbtPlanner& planner, std::int64_t steps, int depth) {
  std::vector<double> t;
  for (int k = 0; k < 3; ++k) t.push_back(BareModelMs(planner, steps, depth));
  std::sort(t.begin(), t.end());
  return t[1];
}

void BM_PlanningStep(benchmark::State& state) {
  const Fixture& fixture = Scenario(static_cast<int>(state.range(0)));
  PomdpAbtPlanner planner;  // Table 1
  const PomdpAbtParams& params = planner.params();
  double total_ms = 0.0;
  double model_steps = 0.0, episodes = 0.0, nodes = 0.0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    state.PauseTiming();
    planner.Reset(seed++, fixture.context);
    state.ResumeTiming();
    const PlanResult result = planner.Plan(fixture.first, PlanningBudget{1e9});
    if (result.status == PlanStatus::kError) throw std::runtime_error(result.message);
    total_ms += result.elapsed_ms;
    model_steps = result.stats.at("model_steps");
    episodes = result.stats.at("episodes");
    nodes = result.stats.at("tree_belief_nodes");
  }
  const double plan_ms = total_ms / static_cast<double>(state.iterations());
  const std::int64_t bare_steps =
      static_cast<std::int64_t>(params.solver.episodes) * params.solver.depth;
  const double bare_ms = MedianOf3(planner, bare_steps, params.solver.depth);
  const double same_steps_ms =
      MedianOf3(planner, static_cast<std::int64_t>(model_steps), params.solver.depth);
  state.counters["plan_ms"] = plan_ms;
  state.counters["episodes"] = episodes;
  state.counters["model_steps"] = model_steps;
  state.counters["belief_nodes"] = nodes;
  state.counters["vehicles"] = static_cast<double>(planner.model()->num_vehicles());
  state.counters["bare_ms"] = bare_ms;
  state.counters["ratio"] = plan_ms / bare_ms;
  state.counters["overhead"] = plan_ms / same_steps_ms;
  state.SetLabel(fixture.context.scenario_name);
}
BENCHMARK(BM_PlanningStep)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_BareModelSteps(benchmark::State& state) {
  const Fixture& fixture = Scenario(static_cast<int>(state.range(0)));
  PomdpAbtPlanner planner;
  planner.Reset(1, fixture.context);
  planner.Plan(fixture.first, PlanningBudget{1e9});  // the model now holds the initial belief
  const PomdpAbtParams& params = planner.params();
  const std::int64_t steps =
      static_cast<std::int64_t>(params.solver.episodes) * params.solver.depth;
  for (auto _ : state) benchmark::DoNotOptimize(BareModelMs(planner, steps, params.solver.depth));
  state.counters["steps"] = static_cast<double>(steps);
  state.counters["ns_per_step"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsIterationInvariantRate |
                                                         benchmark::Counter::kInvert);
  state.SetLabel(fixture.context.scenario_name);
}
BENCHMARK(BM_BareModelSteps)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace merge

BENCHMARK_MAIN();
