// Closed-loop conformance cases (issue 16) for every entry of RegisteredPlanners() but python
// (see DecisionMakingPlanners), with default params at the paper's 1 s control period, on the
// hand-made on-ramp (tests/common/on_ramp.h): the ego follows the paper's Frenet model holding each
// control, other vehicles drive at constant speed (they neither yield nor brake), collisions and
// road bounds are checked at 25 Hz.
//  - DensePlatoon: a platoon at 23 m/s in the target lane with bumper gaps of 20-35 m (the dense
//    entry of issue 16, where the old idm_mobil merged in 0 of 10 runs); the ego enters at
//    20 m/s. Every planner must merge, without a collision and without leaving the road. Known
//    failure: pomdp_abt merges at 18 m/s after 4 s and is run into by the 23 m/s follower -- the
//    paper's model predicts the follower to brake behind the ego by IDM, and this traffic does
//    not (issue 22 measures the model's predictions of followers); asserted like the one below.
//  - JammedTargetLane: the target lane is a standing queue (1.5 m gaps) over its whole length.
//    The right answer is to stop before the merge lane's end; every planner must, without a
//    collision and without leaving the road. (pomdp_abt drove on into the taper until issue 22
//    gave it a braking action and a heuristic that sees the lane's end; this test has no
//    simulator lane-end guard, so it checks the planner itself.) pomdp_abt also with searches of
//    600, 3400 and 9000 episodes: with those it ran into the queue before its actions kept the
//    ego stoppable in the model's own steps (actions.keep_stoppable, brake_steers), and CI's
//    sanitizer build, where the 1 s budget cuts the default search short, caught one.

#include <algorithm>
#include <cmath>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "models/collision.h"
#include "models/vehicle_models.h"
#include "planners/planner.h"
#include "planners/registry.h"
#include "tests/common/closed_loop_harness.h"
#include "tests/common/on_ramp.h"

namespace merge {

// gtest prints a parameter with this (ADL in merge).
void PrintTo(const PlannerRegistration& registration, std::ostream* out) {
  *out << registration.type;
}

namespace {

using testing::Agent;
using testing::kEgoLength;
using testing::kEgoWidth;
using testing::ObserveAt;
using testing::OnRamp;

constexpr double kPeriod = 1.0;    // [s] the paper's control period
constexpr double kSimStep = 0.04;  // 25 Hz

struct Outcome {
  bool merged = false;
  int collisions = 0;       // 25 Hz steps with an overlap
  int off_road_steps = 0;
  EgoState final_state;
};

// One closed-loop run of `planner` (the shared harness, tests/common/closed_loop_harness.h).
Outcome DriveClosedLoop(Planner& planner, const Road& road, EgoState ego, std::vector<Agent> agents,
                        double duration, double budget_ms = 1000.0) {
  testing::ClosedLoopHarness loop(planner, road, ego,
                                  {.period_s = kPeriod,
                                   .sim_step_s = kSimStep,
                                   .seed = 7,
                                   .budget_ms = budget_ms,
                                   .scenario_name = "closed_loop_on_ramp"});
  loop.agents = std::move(agents);
  loop.RunFor(duration);
  return Outcome{loop.merged(), loop.collisions(), loop.off_road_steps(), loop.ego()};
}

class PlannerClosedLoopTest : public ::testing::TestWithParam<PlannerRegistration> {
 protected:
  std::unique_ptr<Planner> Create() const { return GetParam().factory(yaml::RawNode{}); }
  // The paper's 1 s, but pomdp_abt's episode count (10000) alone ends its searches: a sanitizer
  // build reaches fewer episodes in 1 s, and the run would depend on the machine's speed.
  double BudgetMs() const { return GetParam().type == "pomdp_abt" ? 1e6 : 1000.0; }
};

TEST_P(PlannerClosedLoopTest, DensePlatoonEveryPlannerMerges) {
  const Road road = OnRamp();
  // Lane 1's p is x + 100. The platoon's bumper gaps cycle through 20-35 m; its cars span the
  // merge lane now and for the whole run (x from -200 to 520 at the start).
  const double gaps[] = {22.0, 28.0, 35.0, 20.0, 31.0, 25.0, 33.0};
  std::vector<Agent> platoon;
  double p = 800.0 - 180.0;  // front car at x = 520
  for (int i = 0; p > -100.0; ++i) {
    platoon.push_back(Agent{100 + i, 1, p, 23.0});
    p -= 4.5 + gaps[i % 7];
  }
  const std::unique_ptr<Planner> planner = Create();
  const Outcome outcome =
      DriveClosedLoop(*planner, road, EgoState{40.0, 0.0, 20.0, 0}, platoon, 14.0, BudgetMs());
  if (GetParam().type == "pomdp_abt") {  // known failure, see the file's comment
    EXPECT_TRUE(outcome.merged);
    EXPECT_GT(outcome.collisions, 0)
        << "pomdp_abt now merges without a collision: remove its known failure";
    return;
  }
  EXPECT_TRUE(outcome.merged) << "final p " << outcome.final_state.p << " v "
                              << outcome.final_state.v;
  EXPECT_EQ(outcome.collisions, 0);
  EXPECT_EQ(outcome.off_road_steps, 0);
}

// A standing queue over the whole target lane (1.5 m gaps).
std::vector<Agent> JammedQueue(const Road& road) {
  std::vector<Agent> queue;
  int id = 0;
  for (double p = 2.0; p < road.lane(1).length() - 2.0; p += 4.5 + 1.5) {
    queue.push_back(Agent{id++, 1, p, 0.0});
  }
  return queue;
}

// Stopped (or creeping up to the stop point: the paper's r_vel pays for any speed) before the
// merge lane's end, without a collision and on the road.
void ExpectStoppedBeforeTheEnd(const Road& road, const Outcome& outcome) {
  EXPECT_FALSE(outcome.merged);
  EXPECT_EQ(outcome.collisions, 0);
  EXPECT_EQ(outcome.off_road_steps, 0);
  EXPECT_EQ(outcome.final_state.lane, 0);
  EXPECT_LT(outcome.final_state.v, 1.0);
  EXPECT_LT(outcome.final_state.p + 0.5 * kEgoLength, road.lane(0).length());
}

TEST_P(PlannerClosedLoopTest, JammedTargetLaneEveryPlannerStopsBeforeTheLanesEnd) {
  const Road road = OnRamp();
  const std::unique_ptr<Planner> planner = Create();
  ExpectStoppedBeforeTheEnd(road, DriveClosedLoop(*planner, road, EgoState{40.0, 0.0, 20.0, 0},
                                                  JammedQueue(road), 30.0, BudgetMs()));
}

TEST(PomdpAbtClosedLoopTest, JammedTargetLaneStopsBeforeTheLanesEndWithSmallerSearches) {
  const Road road = OnRamp();
  for (const int episodes : {600, 3400, 9000}) {
    SCOPED_TRACE("episodes " + std::to_string(episodes));
    const YAML::Node params =
        YAML::Load("{solver: {episodes: " + std::to_string(episodes) + "}}");
    const std::unique_ptr<Planner> planner =
        CreatePlanner("pomdp_abt", yaml::RawNode{params, "test.yaml", "params", 1});
    // The episode count alone ends each search (no budget cut, so the run is deterministic).
    ExpectStoppedBeforeTheEnd(road, DriveClosedLoop(*planner, road, EgoState{40.0, 0.0, 20.0, 0},
                                                    JammedQueue(road), 30.0, 1e6));
  }
}

// Every registered planner but "python": that type's decisions are those of whichever class a
// config names (its wrapper is tested by the conformance cases and tests/python); the example
// random-shooting planner is a few lines of demonstration and neither merges into the platoon
// nor stops before the jam.
std::vector<PlannerRegistration> DecisionMakingPlanners() {
  std::vector<PlannerRegistration> planners;
  for (const PlannerRegistration& registration : RegisteredPlanners()) {
    if (registration.type != "python") planners.push_back(registration);
  }
  return planners;
}

INSTANTIATE_TEST_SUITE_P(Registry, PlannerClosedLoopTest,
                         ::testing::ValuesIn(DecisionMakingPlanners()),
                         [](const ::testing::TestParamInfo<PlannerRegistration>& info) {
                           return info.param.type;
                         });

}  // namespace
}  // namespace merge
