// The pomdp_abt model must not allocate per simulated step: this executable counts every call of
// the global operator new (as tests/planners/pomdp_abt/solver/abt_allocation_test.cc does for
// the solver) and checks that model steps allocate nothing and that a warm search of Table 1's
// 10,000 episodes allocates (almost) nothing.

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>
#include <string>

#include <gtest/gtest.h>

#include "planners/pomdp_abt/pomdp_abt_planner.h"
#include "scenarios/scenario.h"
#include "scenarios/simulator.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// The replacements pair malloc/aligned_alloc with free, which GCC cannot see through.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void* operator new(std::size_t size, std::align_val_t alignment) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(alignment);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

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
  long before = g_allocations.load();
  for (int k = 0; k < 20000; ++k) {
    if (k % 10 == 0) model.SampleInitialState(rng, state);
    if (k == 10000) model.BeginUpdate();
    model.Step(state, static_cast<int>(rng.UniformInt(35)), rng, next, z);
    model.Heuristic(next);
    state = next;
  }
  model.EndUpdate();
  EXPECT_EQ(g_allocations.load() - before, 0);

  // A second search on the warm pools.
  before = g_allocations.load();
  const abt::PlanResult plan = planner.solver()->Plan();
  const long allocations = g_allocations.load() - before;
  EXPECT_EQ(plan.status, abt::PlanStatus::kOk);
  EXPECT_EQ(plan.stats.episodes, 10000);
  EXPECT_LT(allocations, 50) << "per " << plan.stats.model_steps << " model steps";
}

}  // namespace
}  // namespace merge
