// Closed-loop conformance cases (issue 16) for every entry of RegisteredPlanners(), with default
// params at the paper's 1 s control period, on the hand-made on-ramp (tests/common/on_ramp.h):
// the ego follows the paper's Frenet model holding each control, other vehicles drive at constant
// speed (they neither yield nor brake), collisions and road bounds are checked at 25 Hz.
//  - JammedTargetLane: the target lane is a standing queue (1.5 m gaps) over its whole length.
//    The right answer is to stop before the merge lane's end; every planner must, without a
//    collision and without leaving the road. Known failure: pomdp_abt drives on into the taper
//    (issue 22, "never off the road"); the test asserts that it still does, so fixing it flips
//    the test and the entry below must go.

#include <algorithm>
#include <cmath>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "models/collision.h"
#include "models/vehicle_models.h"
#include "planners/planner.h"
#include "planners/registry.h"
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

Outcome RunClosedLoop(Planner& planner, const Road& road, EgoState ego,
                      std::vector<Agent> agents, double duration) {
  ScenarioContext context;
  context.scenario_name = "closed_loop_on_ramp";
  context.road = &road;
  context.target_lane = 1;
  context.control_period = kPeriod;
  context.ego_length = kEgoLength;
  context.ego_width = kEgoWidth;
  planner.Reset(7, context);
  Outcome outcome;
  EgoControl control;
  const VehicleLimits limits;
  for (double t = 0.0; t < duration - 1e-9; t += kPeriod) {
    const PlanResult result =
        planner.Plan(ObserveAt(road, t, ego, control, agents, kPeriod), PlanningBudget{1000.0});
    EXPECT_NE(result.status, PlanStatus::kError) << result.message;
    control.a = std::clamp(result.control.a, limits.a_min, limits.a_max);
    control.dtheta = std::clamp(result.control.dtheta, -limits.dtheta_max, limits.dtheta_max);
    const int substeps = static_cast<int>(std::ceil(kPeriod / kSimStep - 1e-9));
    for (int k = 0; k < substeps; ++k) {
      ego = StepEgo(road, ego, control, kPeriod / substeps);
      for (Agent& agent : agents) agent.p += agent.v * kPeriod / substeps;
      const OrientedBox box = BoxAt(EgoGlobalPose(road, ego, control.dtheta), kEgoLength,
                                    kEgoWidth);
      for (const Agent& agent : agents) {
        const NonEgoState state{agent.p, agent.v, agent.lane};
        if (BoxesOverlap(box, BoxAt(NonEgoGlobalPose(road, state), agent.length, agent.width))) {
          ++outcome.collisions;
        }
      }
      if (CheckRoadBounds(road, ego, control.dtheta, kEgoLength, kEgoWidth) !=
          RoadBound::kInside) {
        ++outcome.off_road_steps;
      }
      if (ego.lane == 1) outcome.merged = true;
    }
  }
  outcome.final_state = ego;
  return outcome;
}

class PlannerClosedLoopTest : public ::testing::TestWithParam<PlannerRegistration> {
 protected:
  std::unique_ptr<Planner> Create() const { return GetParam().factory(yaml::RawNode{}); }
};

TEST_P(PlannerClosedLoopTest, JammedTargetLaneEveryPlannerStopsBeforeTheLanesEnd) {
  const Road road = OnRamp();
  std::vector<Agent> queue;
  int id = 0;
  for (double p = 2.0; p < road.lane(1).length() - 2.0; p += 4.5 + 1.5) {
    queue.push_back(Agent{id++, 1, p, 0.0});
  }
  const std::unique_ptr<Planner> planner = Create();
  const Outcome outcome = RunClosedLoop(*planner, road, EgoState{40.0, 0.0, 20.0, 0}, queue,
                                        30.0);
  if (GetParam().type == "pomdp_abt") {  // known failure, issue 22
    EXPECT_GT(outcome.off_road_steps + outcome.collisions, 0)
        << "pomdp_abt now stops before the lane's end: remove its known failure (issue 22)";
    return;
  }
  EXPECT_FALSE(outcome.merged);
  EXPECT_EQ(outcome.collisions, 0);
  EXPECT_EQ(outcome.off_road_steps, 0);
  EXPECT_EQ(outcome.final_state.lane, 0);
  EXPECT_LT(outcome.final_state.v, 0.1);
  EXPECT_LT(outcome.final_state.p + 0.5 * kEgoLength, road.lane(0).length());
}

INSTANTIATE_TEST_SUITE_P(Registry, PlannerClosedLoopTest,
                         ::testing::ValuesIn(RegisteredPlanners()),
                         [](const ::testing::TestParamInfo<PlannerRegistration>& info) {
                           return info.param.type;
                         });

}  // namespace
}  // namespace merge
