// Tests of the "pomdp_abt" planner (planners/pomdp_abt/pomdp_abt_planner.h): belief update with
// tree reuse, rebuilds, stats, the time-budget mode, and a closed-loop merge on scenario 1.

#include "planners/pomdp_abt/pomdp_abt_planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "models/vehicle_models.h"
#include "planners/registry.h"
#include "scenarios/scenario.h"
#include "simulation/simulator.h"
#include "tests/common/on_ramp.h"
#include "tests/common/planner_stats.h"
#include "utilities/yaml_fields.h"

namespace merge {
namespace {

using testing::kLaneWidth;

// Lane 0: 300 m merge lane that ends; lane 1 the target lane on its left (p = x + 100).
Road OnRamp() {
  return testing::OnRamp({.taper_m = 0.0,
                          .sample_step_m = 10.0,
                          .dashed_from_m = 0.0,
                          .target_change_allowed = true,
                          .is_onramp = false});
}

// A simple world: the ego integrates the paper's model exactly, the other vehicles drive at
// constant speed along lane 1's centre.
struct World {
  const Road* road = nullptr;
  double t = 0.0;
  EgoState ego{60.0, 0.0, 20.0, 0};
  EgoControl held;
  std::vector<VehicleMeasurement> others;

  Observation Observe() const {
    Observation obs;
    obs.time = t;
    obs.ego.state = ego;
    const VehiclePose pose = EgoGlobalPose(*road, ego, held.dtheta);
    obs.ego.position = pose.position;
    obs.ego.heading = pose.heading;
    obs.ego.dtheta = held.dtheta;
    obs.ego.a = held.a;
    obs.others = others;
    obs.road = road;
    obs.target_lane = 1;
    obs.control_period = 1.0;
    return obs;
  }
  void Advance(const EgoControl& control) {
    held = control;
    ego = StepEgo(*road, ego, control, 1.0);
    for (VehicleMeasurement& m : others) m.position += m.velocity;
    t += 1.0;
  }
};

VehicleMeasurement Vehicle(int id, double x, double vx) {
  VehicleMeasurement m;
  m.track_id = id;
  m.position = Vec2(x, 0.5 * kLaneWidth);
  m.velocity = Vec2(vx, 0.0);
  m.length = 4.6;
  m.width = 1.9;
  return m;
}

ScenarioContext Context(const Road& road) {
  ScenarioContext context;
  context.scenario_name = "pomdp_abt_test";
  context.road = &road;
  context.target_lane = 1;
  context.control_period = 1.0;
  return context;
}

PomdpAbtParams Small() {
  PomdpAbtParams params;
  params.solver.episodes = 400;
  params.solver.particles = 200;
  return params;
}

// The stat `key` of `result`; fails for a key PomdpAbtPlanner does not declare or this call did not
// report.
double Stat(const PlanResult& result, const std::string& key) {
  EXPECT_TRUE(result.stats.count(key)) << key;
  return testing::StatOf<PomdpAbtPlanner>(result, key);
}

TEST(PomdpAbtPlannerTest, ReusesTheTreeAndRebuildsWhenTheVehicleSetChanges) {
  const Road road = OnRamp();
  PomdpAbtPlanner planner(Small());
  planner.Reset(42, Context(road));
  World world;
  world.road = &road;
  world.others = {Vehicle(1, 0.0, 25.0), Vehicle(2, 140.0, 22.0)};

  PlanResult first = planner.Plan(world.Observe(), PlanningBudget{1000.0});
  ASSERT_EQ(first.status, PlanStatus::kOk) << first.message;
  EXPECT_EQ(Stat(first, "belief_rebuilt"), 1.0);
  EXPECT_EQ(Stat(first, "rebuild_reason"), 1.0);
  EXPECT_EQ(Stat(first, "episodes"), 400.0);
  EXPECT_EQ(Stat(first, "root_particles"), 200.0);
  EXPECT_EQ(Stat(first, "vehicles"), 2.0);
  EXPECT_GT(Stat(first, "tree_belief_nodes"), 35.0);
  EXPECT_GE(Stat(first, "action_visits"), 1.0);
  const double a_first = first.control.a;
  EXPECT_GE(a_first, -1.0);
  EXPECT_LE(a_first, 1.0);
  EXPECT_LE(std::abs(first.control.dtheta), yaml::DegreesToRadians(2.0) + 1e-12);

  for (int call = 0; call < 3; ++call) {
    world.Advance(first.control);
    first = planner.Plan(world.Observe(), PlanningBudget{1000.0});
    ASSERT_EQ(first.status, PlanStatus::kOk) << first.message;
    // Consecutive, same vehicles, the ego where the model predicts it: the tree is updated.
    EXPECT_EQ(Stat(first, "belief_rebuilt"), 0.0) << call;
    EXPECT_LT(Stat(first, "ego_prediction_error_m"), 1e-3);
    EXPECT_EQ(Stat(first, "root_particles"), 200.0);
    // The new root is always made by the update's rejection sampling (merging_model.h).
    EXPECT_EQ(Stat(first, "observation_in_tree"), 0.0);
    EXPECT_EQ(Stat(first, "particles_kept"), 0.0);
    EXPECT_EQ(Stat(first, "particles_kept") + Stat(first, "particles_replenished") +
                  Stat(first, "particles_from_measurement"),
              200.0);
    EXPECT_EQ(Stat(first, "depleted") != 0.0, Stat(first, "particles_from_measurement") > 0.0);
  }
  EXPECT_EQ(Stat(first, "belief_rebuilds"), 1.0);

  // A vehicle enters the sensing range: the belief is rebuilt from the measurement.
  world.Advance(first.control);
  world.others.push_back(Vehicle(3, 300.0, 20.0));
  PlanResult entered = planner.Plan(world.Observe(), PlanningBudget{1000.0});
  ASSERT_EQ(entered.status, PlanStatus::kOk);
  EXPECT_EQ(Stat(entered, "belief_rebuilt"), 1.0);
  EXPECT_EQ(Stat(entered, "rebuild_reason"), 2.0);
  EXPECT_EQ(Stat(entered, "vehicles"), 3.0);
  EXPECT_EQ(Stat(entered, "belief_rebuilds"), 2.0);

  // A jump in time: the observation does not continue the previous one.
  world.Advance(entered.control);
  world.t += 5.0;
  const PlanResult jumped = planner.Plan(world.Observe(), PlanningBudget{1000.0});
  EXPECT_EQ(Stat(jumped, "rebuild_reason"), 3.0);
}

TEST(PomdpAbtPlannerTest, MergesPastAStoppedVehicleOnTheMergeLane) {
  // A stopped vehicle 80 m ahead on the merge lane, the target lane free: the ego changes lane
  // (2 deg at 20 m/s cross the lane's half width within 3 s) and passes it without contact.
  const Road road = OnRamp();
  PomdpAbtParams params = Small();
  params.solver.episodes = 3000;
  PomdpAbtPlanner planner(params);
  planner.Reset(7, Context(road));
  World world;
  world.road = &road;
  VehicleMeasurement stopped = Vehicle(1, 140.0, 0.0);
  stopped.position.y() = -0.5 * kLaneWidth;
  world.others = {stopped};
  bool crashed = false;
  for (int call = 0; call < 6; ++call) {
    const PlanResult result = planner.Plan(world.Observe(), PlanningBudget{1000.0});
    ASSERT_EQ(result.status, PlanStatus::kOk);
    world.Advance(result.control);
    const VehiclePose pose = EgoGlobalPose(road, world.ego, world.held.dtheta);
    const Vec2 offset = pose.position - stopped.position;
    crashed = crashed || (std::abs(offset.x()) < 4.6 && std::abs(offset.y()) < 1.95);
  }
  EXPECT_FALSE(crashed);
  EXPECT_EQ(world.ego.lane, 1);
}

TEST(PomdpAbtPlannerTest, TimeBudgetModeStopsAtTheBudget) {
  const Road road = OnRamp();
  PomdpAbtParams params = Small();
  params.solver.episodes = 0;
  params.solver.time_budget_ms = 15.0;
  PomdpAbtPlanner planner(params);
  planner.Reset(1, Context(road));
  World world;
  world.road = &road;
  world.others = {Vehicle(1, 0.0, 25.0)};
  const PlanResult result = planner.Plan(world.Observe(), PlanningBudget{1000.0});
  ASSERT_NE(result.status, PlanStatus::kError);
  // The call is held to the planner's own budget (the smaller one), the belief update included:
  // the search ends at most 0.5 ms (kSearchReserveMs) before the call's deadline.
  EXPECT_EQ(result.budget_ms, 15.0);
  EXPECT_EQ(Stat(result, "stop_by_time"), 1.0);
  EXPECT_GT(Stat(result, "episodes"), 0.0);
  // The whole call, the first call's belief rebuild included, lasts to the search's deadline.
  EXPECT_GE(result.elapsed_ms, 14.5);
  EXPECT_GT(Stat(result, "solver_ms"), 0.0);
}

TEST(PomdpAbtPlannerTest, TheRunnersBudgetHoldsWhenItIsTheSmaller) {
  const Road road = OnRamp();
  PomdpAbtParams params = Small();
  params.solver.episodes = 0;
  params.solver.time_budget_ms = 200.0;
  PomdpAbtPlanner planner(params);
  planner.Reset(1, Context(road));
  World world;
  world.road = &road;
  world.others = {Vehicle(1, 0.0, 25.0)};
  const PlanResult result = planner.Plan(world.Observe(), PlanningBudget{20.0});
  ASSERT_NE(result.status, PlanStatus::kError);
  EXPECT_EQ(result.budget_ms, 20.0);
  EXPECT_EQ(Stat(result, "stop_by_time"), 1.0);
  EXPECT_GE(result.elapsed_ms, 19.0);
  // With the episode limit and no time budget of its own, the runner's budget is the call's.
  PomdpAbtPlanner limited(Small());
  EXPECT_TRUE(std::isinf(limited.OwnBudgetMs()));
}

TEST(PomdpAbtPlannerTest, FactoryReadsParamsStrictly) {
  const YAML::Node good = YAML::Load("{solver: {episodes: 100}, reward: {R_acc: 10}}");
  const auto planner = CreatePlanner("pomdp_abt", yaml::RawNode{good, "test.yaml", "params", 1});
  EXPECT_EQ(planner->type(), "pomdp_abt");
  EXPECT_EQ(static_cast<PomdpAbtPlanner*>(planner.get())->params().solver.episodes, 100);
  const YAML::Node bad = YAML::Load("{reward: {R_accel: 10}}");
  EXPECT_THROW(CreatePlanner("pomdp_abt", yaml::RawNode{bad, "test.yaml", "params", 1}),
               yaml::YamlError);
}

TEST(PomdpAbtPlannerTest, MergesInScenario1WithoutCollision) {
  const ScenarioSpec spec =
      LoadScenario(std::string(MERGE_SOURCE_DIR) + "/configs/scenarios/scenario1.yaml");
  const auto scenario = LoadedScenario::Load(spec);
  PomdpAbtParams params;
  params.solver.episodes = 2000;
  params.solver.particles = 500;
  PomdpAbtPlanner planner(params);
  SimulationSettings settings;  // the paper's period, noise and limits
  ScenarioContext context{
      spec.name,       &scenario->road(),      scenario->target_lane(), settings.control_period,
      settings.limits, scenario->ego_length(), scenario->ego_width()};
  planner.Reset(5, context);
  int calls = 0, rebuilds = 0;
  const Controller controller = [&](const Observation& observation) {
    const PlanResult result = planner.Plan(observation, PlanningBudget{1000.0});
    ++calls;
    rebuilds += result.stats.at("belief_rebuilt") != 0.0 ? 1 : 0;
    ControlDecision decision;
    decision.control = result.control;
    decision.record.status =
        result.status == PlanStatus::kError ? PlanCallStatus::kError : PlanCallStatus::kOk;
    decision.record.message = result.message;
    return decision;
  };
  const SimulationTrace trace = RunClosedLoop(*scenario, settings, controller, 99);
  EXPECT_EQ(trace.termination, TerminationReason::kDuration) << trace.error_message;
  EXPECT_TRUE(trace.collisions.empty());
  double merge_time = -1.0;
  for (const EgoSample& sample : trace.ego) {
    if (sample.lane == scenario->target_lane()) {
      merge_time = sample.t;
      break;
    }
  }
  EXPECT_GE(merge_time, 0.0) << "never merged";
  EXPECT_LE(merge_time, 6.0);
  EXPECT_EQ(calls, 20);
  EXPECT_LT(rebuilds, calls);  // the tree is reused at least sometimes
}

}  // namespace
}  // namespace merge

namespace merge {
namespace {

// Root-parallel mode: two trees, each with half the episodes, pooled at the root.
TEST(PomdpAbtPlannerTest, RootParallelTreesPoolTheirEpisodesAndAreReproducible) {
  const Road road = OnRamp();
  PomdpAbtParams params = Small();
  params.solver.episodes = 400;
  params.solver.threads = 2;
  const auto run = [&](std::uint64_t seed) {
    PomdpAbtPlanner planner(params);
    planner.Reset(seed, Context(road));
    World world;
    world.road = &road;
    world.others = {Vehicle(1, 10.0, 24.0), Vehicle(2, 90.0, 24.0)};
    std::vector<double> controls;
    for (int k = 0; k < 4; ++k) {
      // A budget no sanitizer build reaches: the episode limit ends every search.
      const PlanResult result = planner.Plan(world.Observe(), PlanningBudget{600000.0});
      EXPECT_NE(result.status, PlanStatus::kError) << result.message;
      EXPECT_EQ(Stat(result, "threads"), 2.0);
      EXPECT_EQ(Stat(result, "episodes"), 400.0);  // 2 x 200
      EXPECT_GT(Stat(result, "action_visits"), Stat(result, "episodes") / 35.0);
      controls.push_back(result.control.a);
      controls.push_back(result.control.dtheta);
      world.Advance(result.control);
    }
    return controls;
  };
  // With the episode limit a seed fixes every control, whatever thread runs which tree.
  EXPECT_EQ(run(7), run(7));
  EXPECT_NO_THROW(run(8));
  PomdpAbtParams bad = Small();
  bad.solver.threads = 0;
  EXPECT_FALSE(bad.IsValid());
}

}  // namespace
}  // namespace merge
