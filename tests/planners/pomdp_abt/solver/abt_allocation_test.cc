// The ABT solver must not allocate per simulated step: this executable counts every call of
// the global operator new and checks that, once the solver's pools are warm, a planning step
// of thousands of episodes allocates (almost) nothing, also for a model whose states and
// observations hold std::vector.

#include <cstddef>

#include <gtest/gtest.h>

#include "tests/common/allocation_counter.h"

#include "planners/pomdp_abt/solver/abt_solver.h"
#include "planners/pomdp_abt/solver/examples/car_following_model.h"
#include "planners/pomdp_abt/solver/examples/tag_model.h"

namespace merge::abt {
namespace {

// Plans and updates a few steps of a closed loop to warm the pools, then returns the number of
// allocations made by one more Plan() and Update().
template <class Model>
long AllocationsOfOneWarmStep(Model& model, const SolverParams& params, int warm_steps,
                              std::int64_t* model_steps) {
  Solver<Model> solver(model, params);
  solver.Reset(Rng(5));
  Rng world(6);
  typename Model::State state{};
  typename Model::State next{};
  typename Model::Observation observation{};
  model.SampleInitialState(world, state);
  auto step = [&]() {
    const PlanResult plan = solver.Plan();
    EXPECT_EQ(plan.status, PlanStatus::kOk);
    *model_steps = plan.stats.model_steps;
    const StepResult result = model.Step(state, plan.action, world, next, observation);
    std::swap(state, next);
    EXPECT_FALSE(result.terminal);
    solver.Update(plan.action, observation);
  };
  for (int t = 0; t < warm_steps; ++t) step();
  const long before = testing::AllocationCount();
  step();
  return testing::AllocationCount() - before;
}

TEST(AbtAllocationTest, WarmPlanningStepDoesNotAllocatePerStepWithVectorStates) {
  examples::CarFollowingParams car_params;
  car_params.num_cars = 12;
  examples::CarFollowingModel model(car_params);
  SolverParams params;  // Table 1: 10000 episodes, depth 10, 1000 particles, 35 actions
  params.observation_threshold = 0.5;
  params.replenish_attempts_per_particle = 1.0;
  std::int64_t model_steps = 0;
  const long allocations = AllocationsOfOneWarmStep(model, params, 3, &model_steps);
  EXPECT_GT(model_steps, 10000);
  // A pool may still add a segment now and then; never one allocation per simulated step.
  EXPECT_LE(allocations, 8) << "over " << model_steps << " simulated steps";
}

TEST(AbtAllocationTest, WarmPlanningStepDoesNotAllocatePerStepAtFullDepth) {
  examples::CarFollowingParams car_params;
  car_params.num_cars = 12;
  examples::CarFollowingModel model(car_params);
  SolverParams params;
  params.episodes = 3000;
  params.episode_end = EpisodeEnd::kAtDepth;
  params.observation_threshold = 0.5;
  params.replenish_attempts_per_particle = 1.0;
  std::int64_t model_steps = 0;
  const long allocations = AllocationsOfOneWarmStep(model, params, 3, &model_steps);
  EXPECT_EQ(model_steps, 3000 * 10);
  EXPECT_LE(allocations, 8) << "over " << model_steps << " simulated steps";
}

TEST(AbtAllocationTest, WarmTagPlanningStepDoesNotAllocatePerStep) {
  examples::TagModel model;
  SolverParams params;
  params.episodes = 10000;
  params.max_depth = 90;
  params.ucb_c = 10.0;
  params.discount = 0.95;
  params.num_particles = 5000;
  std::int64_t model_steps = 0;
  const long allocations = AllocationsOfOneWarmStep(model, params, 2, &model_steps);
  EXPECT_GT(model_steps, 10000);
  EXPECT_LE(allocations, 8) << "over " << model_steps << " simulated steps";
}

}  // namespace
}  // namespace merge::abt
