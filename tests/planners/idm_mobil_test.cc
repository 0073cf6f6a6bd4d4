// The IDM/MOBIL baseline (planners/idm_mobil/idm_mobil_planner.h) in closed loop on a hand-made
// on-ramp: the ego is integrated with the paper's Frenet model (StepEgo) holding each control for
// the control period, other vehicles drive at constant speed along their lane and are observed
// exactly (no noise), collisions and road bounds are checked at every 25 Hz step.

#include "planners/idm_mobil/idm_mobil_planner.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "models/collision.h"
#include "models/vehicle_models.h"
#include "planners/registry.h"
#include "tests/common/closed_loop_harness.h"
#include "tests/common/on_ramp.h"
#include "tests/common/planner_stats.h"
#include "utilities/yaml_fields.h"

namespace merge {
namespace {

using testing::Agent;
using testing::kDashedFrom;
using testing::kEgoLength;
using testing::kEgoWidth;
using testing::kLaneWidth;
using testing::kMergeLength;
using testing::kPi;
using testing::kTaper;
using testing::kTargetStartX;
using testing::ObserveAt;
using testing::OnRamp;

using CallRecord = testing::ClosedLoopCall;

// Closed loop of one planner on `road` (target lane 1), zero-order hold of the controls.
class ClosedLoop : public testing::ClosedLoopHarness {
 public:
  ClosedLoop(const Road& road, EgoState ego, double period, IdmMobilParams params = {})
      : ClosedLoopHarness(std::make_unique<IdmMobilPlanner>(params), road, ego,
                          {.period_s = period}) {}
};

// The stat `key` of `result` (NaN if not reported); fails for a key IdmMobilPlanner does not
// declare.
double Stat(const PlanResult& result, const std::string& key) {
  return testing::StatOf<IdmMobilPlanner>(result, key);
}
double Stat(const CallRecord& call, const std::string& key) { return Stat(call.result, key); }

// ---------------------------------------------------------------- closed loop

class EmptyRoadTest : public ::testing::TestWithParam<double> {};

TEST_P(EmptyRoadTest, AcceleratesTowardsDesiredSpeedAndMergesSmoothly) {
  const double period = GetParam();
  const Road road = OnRamp();
  ClosedLoop loop(road, EgoState{10.0, 0.0, 18.0, 0}, period);
  loop.RunFor(40.0);

  EXPECT_EQ(loop.ego().lane, 1);
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);
  EXPECT_EQ(loop.clamps(), 0);  // the planner respects the default vehicle limits itself
  // Merged on the dashed part, before the taper.
  ASSERT_FALSE(std::isnan(loop.switch_time()));
  EXPECT_GT(loop.switch_p_on_merge_lane(), kDashedFrom);
  EXPECT_LT(loop.switch_p_on_merge_lane(), kMergeLength - kTaper);
  // Centred in the target lane, heading along it, close to v_des = 27.8 m/s after 40 s.
  EXPECT_NEAR(loop.ego().d, 0.0, 0.05);
  EXPECT_NEAR(loop.control().dtheta, 0.0, 1e-3);
  EXPECT_GT(loop.ego().v, 26.5);
  EXPECT_LE(loop.ego().v, 27.8);

  // The lane change: from its first call to |d| < 0.25 m in the target lane takes 3-5 s (at the
  // 1 s period the 1 s decision granularity may add up to one period), with no lateral
  // overshoot past the target centre and the speed never decreasing on the free road.
  double start = std::nan(""), settled = std::nan("");
  double max_overshoot = 0.0, v_prev = 0.0;
  for (const CallRecord& call : loop.calls()) {
    if (std::isnan(start) && Stat(call, "changing_lane") == 1.0) start = call.t;
    if (!std::isnan(start) && std::isnan(settled) && call.ego.lane == 1 &&
        std::abs(call.ego.d) < 0.25) {
      settled = call.t;
    }
    if (call.ego.lane == 1) max_overshoot = std::max(max_overshoot, call.ego.d);
    EXPECT_GE(call.ego.v, v_prev - 1e-9) << "t = " << call.t;
    v_prev = call.ego.v;
  }
  ASSERT_FALSE(std::isnan(start));
  ASSERT_FALSE(std::isnan(settled));
  EXPECT_GE(settled - start, 3.0 - period);
  EXPECT_LE(settled - start, 5.0 + period);
  EXPECT_LT(max_overshoot, 0.05);
}

INSTANTIATE_TEST_SUITE_P(ControlPeriods, EmptyRoadTest, ::testing::Values(0.1, 1.0),
                         [](const auto& info) {
                           return info.param < 0.5 ? std::string("period_0_1s")
                                                   : std::string("period_1s");
                         });

TEST(IdmMobilClosedLoopTest, WaitsWhileAVehicleIsAlongsideThenMergesBehindIt) {
  const Road road = OnRamp();
  ClosedLoop loop(road, EgoState{60.0, 0.0, 22.0, 0}, 0.1);
  // Target-lane vehicle exactly alongside (same x), same speed.
  loop.agents.push_back(Agent{7, 1, 60.0 - kTargetStartX, 22.0});
  bool waited = false;
  while (loop.t() < 30.0) {
    const bool alongside = std::abs(loop.AgentX(0) - loop.ego_x()) < 0.5 * (4.5 + kEgoLength) + 2.0;
    const int lane_before = loop.ego().lane;
    const CallRecord& call = loop.Step();
    if (alongside) {
      waited = true;
      EXPECT_EQ(lane_before, 0) << "t = " << call.t;
      EXPECT_EQ(Stat(call, "changing_lane"), 0.0) << "t = " << call.t;
      EXPECT_NE(Stat(call, "gap_accepted"), 1.0) << "t = " << call.t;
      EXPECT_LT(std::abs(call.ego.d), 0.05) << "t = " << call.t;
    }
  }
  EXPECT_TRUE(waited);
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);
  // It merged, behind the vehicle, before the end of the merge lane.
  EXPECT_EQ(loop.ego().lane, 1);
  EXPECT_LT(loop.ego_x(), loop.AgentX(0) - 0.5 * (4.5 + kEgoLength));
  EXPECT_LT(loop.switch_p_on_merge_lane(), kMergeLength);
}

TEST(IdmMobilClosedLoopTest, StopsBeforeTheEndOfTheMergeLaneWhenThereIsNoGap) {
  const Road road = OnRamp();
  ClosedLoop loop(road, EgoState{20.0, 0.0, 25.0, 0}, 0.1);
  // A standing queue over the whole target lane, 1.5 m bumper to bumper.
  int id = 0;
  for (double p = 2.0; p < road.lane(1).length() - 2.0; p += 4.5 + 1.5) {
    loop.agents.push_back(Agent{id++, 1, p, 0.0});
  }
  loop.RunFor(40.0);
  EXPECT_EQ(loop.ego().lane, 0);
  EXPECT_TRUE(std::isnan(loop.switch_time()));
  EXPECT_LT(loop.ego().v, 0.05);
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);
  // Stopped with its front before the end, where the lane is still wider than the car, and
  // close enough to the end that it did not give up early.
  const double front = loop.ego().p + 0.5 * kEgoLength;
  EXPECT_LT(front, road.lane(0).length());
  EXPECT_GE(road.lane(0).Width(front), kEgoWidth);
  EXPECT_GT(front, kMergeLength - kTaper - 40.0);
  for (const CallRecord& call : loop.calls()) {
    EXPECT_EQ(Stat(call, "changing_lane"), 0.0) << "t = " << call.t;
    EXPECT_LT(std::abs(call.ego.d), 0.05) << "t = " << call.t;
  }
}

TEST(IdmMobilClosedLoopTest, StopsInsteadOfRunningOutOfLaneWithTheObstacleOnly) {
  // Ablation check: without the end-of-lane obstacle the same situation runs into the taper.
  const Road road = OnRamp();
  IdmMobilParams params;
  params.end_of_lane_obstacle = false;
  ClosedLoop loop(road, EgoState{20.0, 0.0, 25.0, 0}, 0.1, params);
  int id = 0;
  for (double p = 2.0; p < road.lane(1).length() - 2.0; p += 4.5 + 1.5) {
    loop.agents.push_back(Agent{id++, 1, p, 0.0});
  }
  loop.RunFor(15.0);
  EXPECT_GT(loop.off_road_steps(), 0);
}

TEST(IdmMobilClosedLoopTest, AbortsAStartedChangeWhenAFastVehicleClosesInFromBehind) {
  const Road road = OnRamp();
  ClosedLoop loop(road, EgoState{50.0, 0.0, 20.0, 0}, 0.1);
  // Run until the change is under way but the ego is still well inside its own lane.
  while (loop.t() < 20.0 && !(Stat(loop.Step(), "changing_lane") == 1.0 && loop.ego().d > 0.3)) {
  }
  ASSERT_EQ(loop.ego().lane, 0);
  ASSERT_GT(loop.ego().d, 0.3);
  ASSERT_LT(loop.ego().d, 1.5);
  // A vehicle 12 m behind in the target lane, 10 m/s faster.
  const double p_target = road.MapToLane(0, loop.ego().p, loop.ego().d, 1).p;
  loop.agents.push_back(Agent{9, 1, p_target - 12.0, loop.ego().v + 10.0});
  const CallRecord& call = loop.Step();
  EXPECT_EQ(Stat(call, "changing_lane"), 0.0);
  EXPECT_EQ(Stat(call, "aborts"), 1.0);
  EXPECT_LT(call.result.control.dtheta, 0.0);  // steering back to the centre
  // Back in its own lane until the vehicle has passed; no collision; it merges afterwards (20 s:
  // before the fast vehicle reaches the end of the 900 m target lane).
  while (loop.t() < 20.0) {
    const bool passed = loop.AgentX(0) - loop.ego_x() > 0.5 * (4.5 + kEgoLength);
    if (!passed) {
      EXPECT_EQ(loop.ego().lane, 0) << "t = " << loop.t();
    }
    loop.Step();
  }
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);
  EXPECT_EQ(loop.ego().lane, 1);
}

TEST(IdmMobilClosedLoopTest, FollowsItsLeaderInTheTargetLaneAtTheIdmEquilibriumGap) {
  const Road road = OnRamp();
  // Ego already in the target lane behind a vehicle at 20 m/s.
  ClosedLoop loop(road, EgoState{200.0, 0.0, 20.0, 1}, 0.1);
  // (The leader stays on the 900 m lane for the whole run: 245 + 30 * 20 < 900.)
  loop.agents.push_back(Agent{3, 1, 245.0, 20.0});
  loop.RunFor(30.0);
  const IdmMobilParams params;
  const double gap = loop.agents[0].p - loop.ego().p - 0.5 * (4.5 + kEgoLength);
  EXPECT_NEAR(loop.ego().v, 20.0, 0.05);
  EXPECT_NEAR(gap, IdmEquilibriumGap(20.0, params.Idm()), 0.5);
  EXPECT_EQ(loop.collisions(), 0);
}

TEST(IdmMobilDecisionTest, AStartedChangeIsKeptInAGapTooSmallToStartIn) {
  const Road road = OnRamp();
  // Lane 1's p is x + 100 here. The follower in the target lane drives at the ego's 20 m/s,
  // 4 m behind (bumper to bumper): above keep_min_gap_m = 1.5 m and not closing in, but below
  // the critical lag gap T_lag v_F (1 - s u) = 1.1 s * 20 m/s * (1 - 0.7 u) >= 6.6 m.
  const double follower_p = 210.0 + 100.0 - 4.0 - 0.5 * (kEgoLength + 4.5);
  const std::vector<Agent> tight = {Agent{1, 1, follower_p, 20.0}, Agent{2, 1, 360.0, 22.0}};
  const EgoState in_change{210.0, 0.6, 20.0, 0};
  const EgoControl held{0.0, 0.03};
  // A wide gap: a change starts.
  const std::vector<Agent> wide = {Agent{1, 1, 250.0, 20.0}, Agent{2, 1, 340.0, 22.0}};

  IdmMobilPlanner fresh;
  const PlanResult refused = fresh.Plan(ObserveAt(road, 0.0, in_change, held, tight, 0.1),
                                        PlanningBudget{});
  EXPECT_EQ(Stat(refused, "changing_lane"), 0.0);
  EXPECT_EQ(Stat(refused, "gap_accepted"), 0.0);
  EXPECT_LT(refused.control.dtheta, 0.0);  // back to its own centre

  IdmMobilPlanner committed;
  const PlanResult started = committed.Plan(
      ObserveAt(road, 0.0, EgoState{190.0, 0.0, 20.0, 0}, EgoControl{}, wide, 0.1),
      PlanningBudget{});
  EXPECT_EQ(Stat(started, "changing_lane"), 1.0);
  EXPECT_EQ(Stat(started, "gap_accepted"), 1.0);
  EXPECT_GT(started.control.dtheta, 0.0);
  const PlanResult kept = committed.Plan(ObserveAt(road, 1.0, in_change, held, tight, 0.1),
                                         PlanningBudget{});
  EXPECT_EQ(Stat(kept, "changing_lane"), 1.0);
  EXPECT_GT(kept.control.dtheta, 0.0);  // keeps steering to the target lane

  // Reset forgets the change in progress.
  committed.Reset(1, ScenarioContext{});
  const PlanResult after_reset = committed.Plan(
      ObserveAt(road, 0.0, in_change, held, tight, 0.1), PlanningBudget{});
  EXPECT_EQ(after_reset.control.dtheta, refused.control.dtheta);
  EXPECT_EQ(after_reset.control.a, refused.control.a);
}

TEST(IdmMobilDecisionTest, AlignsWithAGapBehindWhenTheOneAlongsideIsTooSmall) {
  const Road road = OnRamp();
  // A platoon of three at 22 m/s, 12 m bumper to bumper (0.55 s: below T_lead and T_lag),
  // its middle car alongside the ego; behind its last car the lane is open. The ego at 22 m/s
  // reaches the open gap behind soonest (about 5.5 s braking; getting ahead of the platoon takes
  // longer than the lane lasts): it brakes to fall back instead of waiting for the lane's end.
  std::vector<Agent> platoon;
  for (int i = 0; i < 3; ++i) platoon.push_back(Agent{i + 1, 1, 50.0 + 100.0 + i * 16.5, 22.0});
  IdmMobilPlanner planner;
  const PlanResult result = planner.Plan(
      ObserveAt(road, 0.0, EgoState{60.0, 0.0, 22.0, 0}, EgoControl{}, platoon, 0.1),
      PlanningBudget{});
  EXPECT_EQ(Stat(result, "gap_rank"), 0.0);  // the gap behind the platoon
  EXPECT_LT(Stat(result, "a_align_mps2"), -0.5);
  EXPECT_LT(result.control.a, 0.0);
  EXPECT_EQ(Stat(result, "changing_lane"), 0.0);
}

// ---------------------------------------------------------------- lateral controller

TEST(LateralHeadingCommandTest, NeverOvershootsWithinTheHoldAndRespectsItsLimits) {
  const LateralControlLimits limits{1.0, 5.0 * kPi / 180.0, 3.0 * kPi / 180.0};
  for (double period : {0.04, 0.1, 0.5, 1.0}) {
    for (double v : {0.0, 1.0, 8.0, 20.0, 35.0}) {
      for (double error : {-4.0, -1.0, -0.2, -0.01, 0.0, 0.01, 0.3, 2.0, 3.75}) {
        for (double held : {-0.08, -0.02, 0.0, 0.03, 0.0873}) {
          const double c = LateralHeadingCommand(error, v, held, period, limits);
          SCOPED_TRACE(::testing::Message() << "T=" << period << " v=" << v << " e=" << error
                                            << " held=" << held << " -> " << c);
          EXPECT_LE(std::abs(c), limits.dtheta_max + 1e-12);
          // Lateral travel over the hold never passes the target: the new error keeps its sign.
          const double new_error = error + v * std::sin(c) * period;
          if (error > 0.0) {
            EXPECT_GE(new_error, -1e-9);
            EXPECT_LE(c, 0.0);  // never steers away from the target
          } else if (error < 0.0) {
            EXPECT_LE(new_error, 1e-9);
            EXPECT_GE(c, 0.0);
          } else if (v > 0.0) {
            EXPECT_EQ(c, 0.0);
          }
          // |dtheta| grows by at most the rate limit.
          EXPECT_LE(std::abs(c), std::abs(held) + limits.dtheta_rate_max * period + 1e-12);
        }
      }
    }
  }
}

TEST(LateralHeadingCommandTest, ConvergesWithoutOvershootInClosedLoop) {
  const LateralControlLimits limits{1.0, 5.0 * kPi / 180.0, 3.0 * kPi / 180.0};
  for (double period : {0.1, 1.0}) {
    double d = 3.75, dtheta = 0.0;  // error from the target centre [m]
    const double v = 25.0;
    for (double t = 0.0; t < 15.0; t += period) {
      dtheta = LateralHeadingCommand(d, v, dtheta, period, limits);
      d += v * std::sin(dtheta) * period;
      EXPECT_GE(d, 0.0) << "period " << period << " t " << t;
    }
    EXPECT_LT(d, 0.01) << "period " << period;
  }
}

// ---------------------------------------------------------------- parameters

// `text` as the params mapping of a planner entry, as the experiment config hands it over.
yaml::RawNode Params(const std::string& text) {
  return yaml::RawNode{yaml::ParseYamlString(text, "planner.yaml"), "planner.yaml", "params", 1};
}

TEST(IdmMobilParamsTest, DefaultsAreValidAndDocumented) {
  const IdmMobilParams params;
  std::string error;
  EXPECT_TRUE(params.IsValid(&error)) << error;
  EXPECT_EQ(params.v_des, 27.8);
  // The calibrated gap-acceptance rule (planners/common/gap_acceptance.h).
  EXPECT_EQ(params.acceptance.lead_time, 0.8);
  EXPECT_EQ(params.acceptance.lag_time, 1.1);
  EXPECT_EQ(params.acceptance.min_gap, 3.0);
  EXPECT_TRUE(params.end_of_lane_obstacle);
  EXPECT_TRUE(params.Idm().IsValid());

  IdmMobilParams bad;
  bad.a_min = 0.5;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("a_min"), std::string::npos) << error;
  EXPECT_THROW(IdmMobilPlanner{bad}, std::invalid_argument);
}

TEST(IdmMobilParamsTest, ReadsKnownKeysWithUnitsAndDegrees) {
  const auto planner = MakeIdmMobilPlanner(
      Params("acceptance: {lag_time_s: 1.5}\nv_des_mps: 30\ndtheta_max_deg: 4\n"
             "end_of_lane_obstacle: false\n"));
  ASSERT_NE(planner, nullptr);
  EXPECT_EQ(planner->type(), "idm_mobil");
  const auto& params = dynamic_cast<const IdmMobilPlanner&>(*planner).params();
  EXPECT_EQ(params.acceptance.lag_time, 1.5);
  EXPECT_EQ(params.v_des, 30.0);
  EXPECT_DOUBLE_EQ(params.dtheta_max, 4.0 * kPi / 180.0);
  EXPECT_FALSE(params.end_of_lane_obstacle);
  EXPECT_EQ(params.acceptance.lead_time, 0.8);  // untouched default
  // The writer's output reads back to the same values.
  const IdmMobilParams again =
      yaml::LoadYamlString<IdmMobilParams>(yaml::SaveYamlString(params), "saved.yaml");
  EXPECT_EQ(again.acceptance.lag_time, params.acceptance.lag_time);
  EXPECT_EQ(again.dtheta_max, params.dtheta_max);
  EXPECT_EQ(again.end_of_lane_obstacle, params.end_of_lane_obstacle);
}

TEST(IdmMobilParamsTest, AbsentParamsGiveTheDefaults) {
  const auto planner = MakeIdmMobilPlanner(yaml::RawNode{});
  const auto& params = dynamic_cast<const IdmMobilPlanner&>(*planner).params();
  EXPECT_EQ(params.acceptance.lag_time, IdmMobilParams{}.acceptance.lag_time);
  EXPECT_EQ(params.keep_min_gap, IdmMobilParams{}.keep_min_gap);
}

TEST(IdmMobilParamsTest, UnknownKeyIsAnErrorNamingFileLineAndKey) {
  try {
    MakeIdmMobilPlanner(Params("v_des_mps: 30\npolitness: 0.4\n"));
    FAIL() << "expected yaml::YamlError";
  } catch (const yaml::YamlError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("planner.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("params.politness"), std::string::npos) << what;
    EXPECT_EQ(error.line(), 2) << what;
  }
}

TEST(IdmMobilParamsTest, BadValuesAreErrors) {
  EXPECT_THROW(MakeIdmMobilPlanner(Params("a_min_mps2: 1.0\n")), yaml::YamlError);
  EXPECT_THROW(MakeIdmMobilPlanner(Params("acceptance: {lag_brake_mps2: -1}\n")),
               yaml::YamlError);
  EXPECT_THROW(MakeIdmMobilPlanner(Params("dtheta_max_deg: 90\n")), yaml::YamlError);
  EXPECT_THROW(MakeIdmMobilPlanner(Params("v_des_mps: \"30\"\n")), yaml::YamlError);
  EXPECT_THROW(MakeIdmMobilPlanner(Params("end_of_lane_obstacle: 2\n")), yaml::YamlError);
}

TEST(IdmMobilParamsTest, TheRegistryCreatesIt) {
  const auto planner = CreatePlanner("idm_mobil", yaml::RawNode{});
  ASSERT_NE(planner, nullptr);
  EXPECT_EQ(planner->type(), "idm_mobil");
}

}  // namespace
}  // namespace merge
