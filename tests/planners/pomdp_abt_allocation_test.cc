// The pomdp_abt model must not allocate per simulated step: this executable counts every call of
// the global operator new (as tests/planners/pomdp_abt/solver/abt_allocation_test.cc does for
// the solver) and checks that model steps allocate nothing and that a warm search of Table 1's
// 10,000 episodes allocates (almost) nothing.

#include <cstddef>
#include <string>

#include <gtest/gtest.h>

#include "tests/common/allocation_counter.h"

#include "planners/pomdp_abt/pomdp_abt_planner.h"
#include "scenarios/scenario.h"
#include "simulation/simulator.h"

namespace merge {
namespace {

TEST(PomdpAbtAllocationTest, ModelStepsAndAWarmSearchDoNotAllocate) {
  const ScenarioSpec spec =
      LoadScenario(std::string(MERGE_SOURCE_DIR) + "/configs/scenarios/scenario2.yaml");
  const auto scenario = LoadedScenario::Load(spec);
  SimulationSettings settings;
  Observation first;
  RunClosedLoop(
      *scenario, settings,
      [&first](const Observation& observation) {
        first = observation;
        ControlDecision decision;
        decision.record.status = PlanCallStatus::kError;  // ends the run: only the capture
        return decision;
      },
      1);
  ASSERT_FALSE(first.others.empty());
  PomdpAbtPlanner planner;  // Table 1
  planner.Reset(3, ScenarioContext{spec.name, &scenario->road(), scenario->target_lane(),
                                   settings.control_period, settings.limits,
                                   scenario->ego_length(), scenario->ego_width()});
  ASSERT_EQ(planner.Plan(first, PlanningBudget{1e9}).status, PlanStatus::kOk);

  // Bare model steps, search and update phase, from root particles.
  MergingModel& model = *planner.model();
  abt::Rng rng(9);
  MergingModel::State state, next;
  MergingModel::Observation z;
  long before = testing::AllocationCount();
  for (int k = 0; k < 20000; ++k) {
    if (k % 10 == 0) model.SampleInitialState(rng, state);
    if (k == 10000) model.BeginUpdate();
    model.Step(state, static_cast<int>(rng.UniformInt(35)), rng, next, z);
    model.Heuristic(next);
    state = next;
  }
  model.EndUpdate();
  EXPECT_EQ(testing::AllocationCount() - before, 0);

  // A second search on the warm pools.
  before = testing::AllocationCount();
  const abt::PlanResult plan = planner.solver()->Plan();
  const long allocations = testing::AllocationCount() - before;
  EXPECT_EQ(plan.status, abt::PlanStatus::kOk);
  EXPECT_EQ(plan.stats.episodes, 10000);
  EXPECT_LT(allocations, 50) << "per " << plan.stats.model_steps << " model steps";
}

}  // namespace
}  // namespace merge
