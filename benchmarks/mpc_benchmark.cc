// Planning time of the MPC baseline (planners/mpc/mpc_planner.h) on a hand-made on-ramp with a
// dense target lane (six vehicles at 23-26 m/s, about 30 m apart, like scenario 2). The issue's
// budget is plan_ms_p95 <= 50 on the paper experiment; the runner measures that end to end, this
// benchmark isolates the planner.
//   BM_MpcFirstCall    one call right after Reset (no warm start, corridor tables built)
//   BM_MpcClosedLoop   a 10 s closed loop (StepEgo, zero-order hold) at the given control period;
//                      counters: plan_ms_mean / plan_ms_max per call, iterations per call

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "models/vehicle_models.h"
#include "planners/mpc/mpc_planner.h"
#include "tests/common/on_ramp.h"

namespace merge {
namespace {

using testing::kLaneWidth;

// Lane 0: 300 m merge lane along y = -1.875 (change allowed from 40 m); lane 1: target lane
// along y = +1.875, x in [-100, 800].
Road OnRamp() {
  return testing::OnRamp({.taper_m = 0.0,
                          .sample_step_m = 5.0,
                          .dashed_from_m = testing::kDashedFrom,
                          .target_change_allowed = false,
                          .is_onramp = false});
}

struct Agent {
  double x = 0.0;  // on the target lane's centreline y = 1.875
  double v = 0.0;
};

std::vector<Agent> DenseTraffic() {
  return {{-20.0, 25.0}, {12.0, 24.0}, {40.0, 23.5}, {75.0, 26.0}, {105.0, 24.5}, {140.0, 23.0}};
}

Observation Observe(const Road& road, double t, const EgoState& ego, const EgoControl& held,
                    const std::vector<Agent>& agents, double period) {
  Observation obs;
  obs.time = t;
  obs.ego.state = ego;
  const VehiclePose pose = EgoGlobalPose(road, ego, held.dtheta);
  obs.ego.position = pose.position;
  obs.ego.heading = pose.heading;
  obs.ego.dtheta = held.dtheta;
  obs.ego.a = held.a;
  for (std::size_t i = 0; i < agents.size(); ++i) {
    VehicleMeasurement m;
    m.track_id = static_cast<int>(i);
    m.position = Vec2(agents[i].x, 0.5 * kLaneWidth);
    m.velocity = Vec2(agents[i].v, 0.0);
    m.length = 4.6;
    m.width = 1.9;
    obs.others.push_back(m);
  }
  obs.road = &road;
  obs.target_lane = 1;
  obs.control_period = period;
  return obs;
}

ScenarioContext Context(const Road& road, double period) {
  ScenarioContext context;
  context.road = &road;
  context.target_lane = 1;
  context.control_period = period;
  return context;
}

void BM_MpcFirstCall(benchmark::State& state) {
  const Road road = OnRamp();
  const Observation obs =
      Observe(road, 0.0, EgoState{50.0, 0.0, 21.0, 0}, {}, DenseTraffic(), 0.5);
  MpcPlanner planner;
  for (auto _ : state) {
    state.PauseTiming();
    planner.Reset(1, Context(road, 0.5));
    state.ResumeTiming();
    benchmark::DoNotOptimize(planner.Plan(obs, PlanningBudget{500.0}));
  }
}
BENCHMARK(BM_MpcFirstCall)->Unit(benchmark::kMillisecond);

void BM_MpcClosedLoop(benchmark::State& state) {
  const double period = state.range(0) / 1000.0;
  const Road road = OnRamp();
  MpcPlanner planner;
  double total_ms = 0.0, max_ms = 0.0, iterations = 0.0;
  int calls = 0;
  for (auto _ : state) {
    planner.Reset(1, Context(road, period));
    EgoState ego{50.0, 0.0, 21.0, 0};
    EgoControl held;
    std::vector<Agent> agents = DenseTraffic();
    for (double t = 0.0; t < 10.0 - 1e-9; t += period) {
      const PlanResult result =
          planner.Plan(Observe(road, t, ego, held, agents, period), PlanningBudget{1000.0});
      total_ms += result.elapsed_ms;
      max_ms = std::max(max_ms, result.elapsed_ms);
      iterations += result.stats.at("iterations_total");
      ++calls;
      held = result.control;
      const int n = static_cast<int>(std::ceil(period / 0.04 - 1e-9));
      for (int k = 0; k < n; ++k) ego = StepEgo(road, ego, held, period / n);
      for (Agent& agent : agents) agent.x += agent.v * period;
    }
  }
  state.counters["plan_ms_mean"] = total_ms / std::max(calls, 1);
  state.counters["plan_ms_max"] = max_ms;
  state.counters["iterations_per_call"] = iterations / std::max(calls, 1);
}
BENCHMARK(BM_MpcClosedLoop)->Arg(500)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace merge

BENCHMARK_MAIN();
