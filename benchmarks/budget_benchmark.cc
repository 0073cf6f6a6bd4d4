// Does every planner keep its time budget? One planning call per planner at several budgets, on
// the dense platoon of the conformance suite (tests/planners/planner_closed_loop_test.cc: 20-35 m
// gaps at 23 m/s over the whole target lane, about 20 vehicles in range), the ego on the merge
// lane alongside it. Issue 17's requirement: wall time per call at most budget + 2 ms at p99 and
// never more than budget + 10 %, the planner's belief update and preprocessing included.
//
//   BM_PlanAtBudget/<planner>/<budget_ms>
//
// Each iteration is one call of a run of kCallsPerRun consecutive calls (0.5 s apart, the
// traffic and the ego moving on), so updates of a kept belief or a warm start are timed as in a
// run; Reset before each run is not timed. The time reported is the planner's own wall time
// (PlanResult::elapsed_ms, steady clock, manual timing). Counters: budget_ms (what the call was
// given), p99_ms, max_ms, over_budget (share of calls above budget), over_2ms (share above
// budget + 2 ms), over_10pct (share above budget x 1.1).
// pomdp_abt runs with `solver.episodes: 0`, so the budget alone ends its search (with Table 1's
// 10,000 episodes it stops earlier whenever the episodes take less than the budget);
// idm_mobil and pdm_rules take no budget (they finish in about 1 and 5 ms whatever they get).

#include <benchmark/benchmark.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "planners/planner.h"
#include "planners/registry.h"
#include "tests/common/on_ramp.h"

namespace merge {

using testing::Agent;

constexpr int kCallsPerRun = 8;
constexpr double kPeriod = 0.5;  // [s] between the calls of a run

std::vector<Agent> DensePlatoonAt(double t) {
  const double gaps[] = {22.0, 28.0, 35.0, 20.0, 31.0, 25.0, 33.0};
  std::vector<Agent> platoon;
  double p = 800.0 - 180.0;
  for (int i = 0; p > -100.0; ++i) {
    platoon.push_back(Agent{100 + i, 1, p + 23.0 * t, 23.0});
    p -= 4.5 + gaps[i % 7];
  }
  return platoon;
}

struct PlannerUnderTest {
  std::string type;
  std::string params;  // YAML
};

void BM_PlanAtBudget(benchmark::State& state, const PlannerUnderTest& under_test) {
  const double budget_ms = static_cast<double>(state.range(0));
  const Road road = testing::OnRamp();
  const YAML::Node params = YAML::Load(under_test.params);
  const std::unique_ptr<Planner> planner =
      CreatePlanner(under_test.type, yaml::RawNode{params, "budget_benchmark", "params", 1});
  ScenarioContext context;
  context.road = &road;
  context.target_lane = 1;
  context.control_period = kPeriod;
  context.budget_ms = budget_ms;
  std::vector<Observation> run;
  for (int k = 0; k < kCallsPerRun; ++k) {
    const double t = k * kPeriod;
    run.push_back(testing::ObserveAt(road, t, EgoState{60.0 + 22.0 * t, 0.0, 22.0, 0},
                                     EgoControl{}, DensePlatoonAt(t), kPeriod));
  }
  std::vector<double> times;
  int call = 0;
  for (auto _ : state) {
    if (call % kCallsPerRun == 0) {
      state.PauseTiming();
      planner->Reset(1 + static_cast<std::uint64_t>(call / kCallsPerRun), context);
      state.ResumeTiming();
    }
    const PlanResult result = planner->Plan(run[static_cast<std::size_t>(call % kCallsPerRun)],
                                            PlanningBudget{budget_ms});
    ++call;
    if (result.status == PlanStatus::kError) {
      state.SkipWithError(result.message.c_str());
      break;
    }
    state.SetIterationTime(result.elapsed_ms * 1e-3);
    times.push_back(result.elapsed_ms);
    benchmark::DoNotOptimize(result.control);
  }
  if (times.empty()) return;
  std::sort(times.begin(), times.end());
  const auto share_above = [&](double limit) {
    return static_cast<double>(times.end() - std::upper_bound(times.begin(), times.end(), limit)) /
           static_cast<double>(times.size());
  };
  const std::size_t p99 = std::min(times.size() - 1, static_cast<std::size_t>(0.99 * times.size()));
  state.counters["budget_ms"] = budget_ms;
  state.counters["p99_ms"] = times[p99];
  state.counters["max_ms"] = times.back();
  state.counters["over_budget"] = share_above(budget_ms);
  state.counters["over_2ms"] = share_above(budget_ms + 2.0);
  state.counters["over_10pct"] = share_above(budget_ms * 1.1);
}

}  // namespace merge

// Each (planner, budget) is registered on its own so that each gets its own number of calls:
// enough for a p99 at the small budgets (4 s of calls), two runs at the large ones.
int main(int argc, char** argv) {
  using merge::PlannerUnderTest;
  const std::vector<PlannerUnderTest> planners = {
      {"pomdp_abt", "{solver: {episodes: 0}}"},
      {"mpc", "{}"},
      {"ompl_sst", "{}"},
      {"idm_mobil", "{}"},
      {"pdm_rules", "{}"},
  };
  for (const PlannerUnderTest& planner : planners) {
    for (const int budget : {5, 10, 20, 50, 100, 200, 500}) {
      benchmark::RegisterBenchmark(("BM_PlanAtBudget/" + planner.type).c_str(),
                                   [planner](benchmark::State& state) {
                                     merge::BM_PlanAtBudget(state, planner);
                                   })
          ->Arg(budget)
          ->Iterations(std::max(2 * merge::kCallsPerRun, 4000 / budget))
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
