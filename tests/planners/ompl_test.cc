// The OMPL SST baseline (planners/ompl/): the space-time model on its own (corridor, prediction,
// propagation against the simulator's StepEgo, validity, goal, cost), the planner in closed loop
// on a hand-made on-ramp (the ego integrated with StepEgo at 25 Hz holding each control for the
// period, other vehicles at constant speed, observed exactly), seeding, warm start, the rule
// seeds and the gap-biased sampling (issue 16), the safest-plan fallback and the failure rate.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "models/collision.h"
#include "models/vehicle_models.h"
#include "planners/ompl/ompl_sst_planner.h"
#include "planners/ompl/space_time_merge.h"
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

constexpr double kSimStep = 0.04;  // 25 Hz, the recordings' frame period
constexpr double kPeriod = 1.0;

ScenarioContext Context(const Road& road) {
  ScenarioContext context;
  context.scenario_name = "on_ramp";
  context.road = &road;
  context.target_lane = 1;
  context.control_period = kPeriod;
  context.ego_length = kEgoLength;
  context.ego_width = kEgoWidth;
  return context;
}

// Fast enough for unit tests, large enough to merge reliably here.
OmplSstParams TestParams() {
  OmplSstParams params;
  params.max_iterations = 1500;
  return params;
}

// A generous budget: the iteration cap, not the clock, ends every search.
PlanningBudget Generous() { return PlanningBudget{60000.0}; }

// The stat `key` of `result` (NaN if not reported); fails for a key OmplSstPlanner does not
// declare.
double Stat(const PlanResult& result, const std::string& key) {
  return testing::StatOf<OmplSstPlanner>(result, key);
}

using CallRecord = testing::ClosedLoopCall;

// Closed loop of the SST planner on `road` (target lane 1) at the paper's period, generous budget.
class ClosedLoop : public testing::ClosedLoopHarness {
 public:
  ClosedLoop(const Road& road, EgoState ego, OmplSstParams params = TestParams(),
             std::uint64_t seed = 7)
      : ClosedLoopHarness(std::make_unique<OmplSstPlanner>(params), road, ego,
                          {.period_s = kPeriod,
                           .seed = seed,
                           .budget_ms = Generous().time_ms,
                           .require_ok = true,
                           .end_of_merge_lane_is_off_road = true}) {}
  double switch_p() const { return switch_p_on_merge_lane(); }  // NaN before the switch
};

// A fixture for the model alone: corridor and prediction for one observation.
struct ModelFixture {
  explicit ModelFixture(std::vector<Agent> agents, EgoState ego = EgoState{100.0, 0.0, 20.0, 0})
      : road(OnRamp()),
        observation(ObserveAt(road, 0.0, ego, EgoControl{}, agents, kPeriod)),
        corridor(road, 1, 0, Side::kRight, kEgoWidth, params.usable_width_margin),
        traffic(road, observation.others, params, 0.2, 100),
        problem(road, corridor, traffic, params, VehicleLimits{}, kEgoLength, kEgoWidth) {}
  SpaceTimeMergeParams params;
  Road road;
  Observation observation;
  MergeCorridor corridor;
  PredictedTraffic traffic;
  SpaceTimeMergeProblem problem;
};

// ---------------------------------------------------------------- params

TEST(OmplSstParamsTest, DefaultsAreValidAndYamlIsReadStrictly) {
  EXPECT_TRUE(OmplSstParams{}.IsValid());
  const OmplSstParams read = yaml::LoadYamlString<OmplSstParams>(
      "max_iterations: 500\ngoal_dtheta_tolerance_deg: 2.0\nprediction: idm\n", "params.yaml");
  EXPECT_EQ(read.max_iterations, 500);
  EXPECT_NEAR(read.model.goal_dtheta_tolerance, 2.0 * kPi / 180.0, 1e-12);
  EXPECT_EQ(read.model.prediction, TrafficPrediction::kIdm);
  EXPECT_THROW(yaml::LoadYamlString<OmplSstParams>("max_iteration: 5\n", "params.yaml"),
               yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<OmplSstParams>("prediction: magic\n", "params.yaml"),
               yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<OmplSstParams>("budget_fraction: 1.5\n", "params.yaml"),
               yaml::YamlError);
  // Issue 16's keys; the seed policy is read into its defaults (a 1.0 s IDM headway).
  const OmplSstParams seeds = yaml::LoadYamlString<OmplSstParams>(
      "gap_bias_probability: 0.5\nrule_seeds: false\nseed_gaps: 1\n"
      "seed_policy: {v_des_mps: 25.0}\n",
      "params.yaml");
  EXPECT_EQ(seeds.gap_bias_probability, 0.5);
  EXPECT_FALSE(seeds.rule_seeds);
  EXPECT_EQ(seeds.seed_gaps, 1);
  EXPECT_EQ(seeds.seed_policy.v_des, 25.0);
  EXPECT_EQ(seeds.seed_policy.tau, 1.0);
  EXPECT_THROW(yaml::LoadYamlString<OmplSstParams>("gap_bias_probability: 1.5\n", "params.yaml"),
               yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<OmplSstParams>("seed_gaps: -1\n", "params.yaml"),
               yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<OmplSstParams>("seed_policy: {tau: 1.0}\n", "params.yaml"),
               yaml::YamlError);
  OmplSstParams bad;
  bad.model.min_plan_duration = bad.model.horizon_s;
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("min_plan_duration_s"), std::string::npos);
  EXPECT_THROW(OmplSstPlanner{bad}, std::invalid_argument);
  OmplSstParams bad_policy;
  bad_policy.seed_policy.k_speed = 0.0;
  EXPECT_FALSE(bad_policy.IsValid(&error));
  EXPECT_NE(error.find("seed_policy"), std::string::npos);
}

TEST(OmplSstParamsTest, RegistryCreatesTheTypeFromYaml) {
  const std::unique_ptr<Planner> planner = MakeOmplSstPlanner(yaml::RawNode{});
  ASSERT_NE(planner, nullptr);
  EXPECT_EQ(planner->type(), "ompl_sst");
}

// ---------------------------------------------------------------- model

TEST(MergeCorridorTest, AllowsTheMergeLaneOnlyWhereItIsAlongsideUsableAndDashed) {
  const ModelFixture f({});
  const MergeCorridor& c = f.corridor;
  const double ramp = -kLaneWidth;  // merge lane centre in the target frame
  EXPECT_TRUE(c.Inside(200.0, 0.0, 0.0, kEgoLength, kEgoWidth));                // target lane
  EXPECT_TRUE(c.Inside(200.0, ramp, 0.0, kEgoLength, kEgoWidth));               // merge lane x=100
  EXPECT_TRUE(c.Inside(200.0, -0.5 * kLaneWidth, 0.0, kEgoLength, kEgoWidth));  // straddling
  EXPECT_FALSE(c.Inside(50.0, ramp, 0.0, kEgoLength, kEgoWidth));  // x = -50: no ramp there
  EXPECT_FALSE(c.Inside(130.0, -0.5 * kLaneWidth, 0.0, kEgoLength, kEgoWidth));  // solid line
  EXPECT_TRUE(c.Inside(130.0, ramp, 0.0, kEgoLength, kEgoWidth));         // x = 30, in the ramp
  EXPECT_FALSE(c.Inside(200.0, ramp - 1.0, 0.0, kEgoLength, kEgoWidth));  // past its outer edge
  EXPECT_FALSE(c.Inside(200.0, 1.2, 0.0, kEgoLength, kEgoWidth));         // past the far edge
  EXPECT_FALSE(c.Inside(395.0, ramp, 0.0, kEgoLength, kEgoWidth));        // x = 295: in the taper
  EXPECT_FALSE(c.Inside(420.0, ramp, 0.0, kEgoLength, kEgoWidth));        // past the lane's end
  // The usable end lies in the taper, where the width falls below ego width + margin.
  const std::optional<double> end = c.RampEnd(200.0);
  ASSERT_TRUE(end.has_value());
  EXPECT_GT(*end, 100.0 + kMergeLength - kTaper);
  EXPECT_LT(*end, 100.0 + kMergeLength);
  EXPECT_NEAR(f.road.lane(0).Width(*end - 100.0), kEgoWidth + 0.3, 0.1);
  EXPECT_FALSE(c.RampEnd(50.0).has_value());
  EXPECT_NEAR(c.OuterEdge(150.0, 250.0), -0.5 * kLaneWidth - kLaneWidth, 1e-3);
}

TEST(SpaceTimeMergeProblemTest, PropagationIsTheSimulatorsEgoModelInTheTargetLane) {
  const ModelFixture f({});
  SpaceTimeState s{250.0, 0.3, 20.0, 0.0, 0.0, 0.0};
  EgoState e{250.0, 0.3, 20.0, 1};
  const EgoControl control{1.2, 0.04};
  for (int k = 0; k < 25; ++k) e = StepEgo(f.road, e, control, kSimStep);
  s = f.problem.Propagate(s, control, 1.0);
  EXPECT_NEAR(s.p, e.p, 1e-9);
  EXPECT_NEAR(s.d, e.d, 1e-9);
  EXPECT_NEAR(s.v, e.v, 1e-9);
  EXPECT_DOUBLE_EQ(s.t, 1.0);
  EXPECT_EQ(s.a, control.a);
  EXPECT_EQ(s.dtheta, control.dtheta);
  // Braking stops, it does not reverse.
  const SpaceTimeState stopped = f.problem.Propagate(s, EgoControl{-4.0, 0.0}, 10.0);
  EXPECT_EQ(stopped.v, 0.0);
  EXPECT_GT(stopped.p, s.p);
}

TEST(SpaceTimeMergeProblemTest, StartStateIsTheEgoMappedIntoTheTargetLane) {
  const ModelFixture f({}, EgoState{120.0, 0.4, 21.0, 0});
  const SpaceTimeState start = f.problem.StartState(f.observation);
  EXPECT_NEAR(start.p, 220.0, 1e-6);
  EXPECT_NEAR(start.d, 0.4 - kLaneWidth, 1e-6);
  EXPECT_EQ(start.v, 21.0);
  EXPECT_EQ(start.t, 0.0);
  EXPECT_NEAR(start.dtheta, 0.0, 1e-9);
}

TEST(PredictedTrafficTest, ConstantVelocityAlongTheLaneWithGrowingMargins) {
  const ModelFixture f({Agent{1, 1, 300.0, 25.0}});
  ASSERT_EQ(f.traffic.num_steps(), 100);
  const OrientedBox& now = f.traffic.BoxesAt(0).front();
  const OrientedBox& later = f.traffic.BoxesAt(10).front();  // t = 2 s
  EXPECT_NEAR(now.center.x(), 200.0, 1e-6);
  EXPECT_NEAR(later.center.x(), 250.0, 1e-6);
  EXPECT_NEAR(later.center.y(), 0.5 * kLaneWidth, 1e-6);
  const double headway = f.params.time_headway * 25.0;  // [m] at each end
  EXPECT_NEAR(now.length, 4.5 + 2.0 * (f.params.margin_lon + headway), 1e-9);
  EXPECT_NEAR(later.length,
              4.5 + 2.0 * (f.params.margin_lon + 2.0 * f.params.margin_lon_growth + headway), 1e-9);
  EXPECT_NEAR(later.width, 1.8 + 2.0 * f.params.margin_lat, 1e-12);
}

TEST(PredictedTrafficTest, TheHeadwayRampsUpOnlyForAVehicleTheEgoIsAlreadyTooCloseTo) {
  const SpaceTimeMergeParams params;
  const Road road = OnRamp();
  // Ego in the target lane at x = 200; vehicle 1 is 10 m ahead (bumper to bumper, < 0.8 s * 20
  // m/s), vehicle 2 is 60 m ahead.
  const Observation obs = ObserveAt(road, 0.0, EgoState{300.0, 0.0, 20.0, 1}, EgoControl{},
                                    {Agent{1, 1, 314.5, 20.0}, Agent{2, 1, 364.5, 20.0}}, kPeriod);
  const OrientedBox ego =
      BoxAt(VehiclePose{obs.ego.position, obs.ego.heading}, kEgoLength, kEgoWidth);
  const PredictedTraffic traffic(road, obs.others, params, 0.1, 40, &ego);
  const double full = 4.5 + 2.0 * (params.margin_lon + params.time_headway * 20.0);
  EXPECT_NEAR(traffic.BoxesAt(0)[0].length, 4.5 + 2.0 * params.margin_lon, 1e-9);
  EXPECT_NEAR(traffic.BoxesAt(0)[1].length, full, 1e-9);
  // t = 1.5 s: half of the headway for the close vehicle.
  EXPECT_NEAR(traffic.BoxesAt(15)[0].length,
              4.5 + 2.0 * (params.margin_lon + 1.5 * params.margin_lon_growth +
                           0.5 * params.time_headway * 20.0),
              1e-9);
}

TEST(PredictedTrafficTest, IdmSlowsAFollowerBehindAStandingVehicle) {
  SpaceTimeMergeParams params;
  params.prediction = TrafficPrediction::kIdm;
  const Road road = OnRamp();
  const Observation obs = ObserveAt(road, 0.0, EgoState{100.0, 0.0, 20.0, 0}, EgoControl{},
                                    {Agent{1, 1, 300.0, 20.0}, Agent{2, 1, 360.0, 0.0}}, kPeriod);
  const PredictedTraffic traffic(road, obs.others, params, 0.2, 50);
  const double x_cv = 200.0 + 20.0 * 10.0;
  const double x_idm = traffic.BoxesAt(50)[0].center.x();
  EXPECT_LT(x_idm, x_cv - 50.0);
  EXPECT_LT(x_idm, traffic.BoxesAt(50)[1].center.x() - 4.5);  // behind the standing vehicle
  EXPECT_NEAR(traffic.BoxesAt(50)[1].center.x(), 260.0, 0.01);
}

TEST(SpaceTimeMergeProblemTest, ValidityChecksTrafficAtTheStatesTimeAndThePresentIsValid) {
  const ModelFixture f({Agent{1, 1, 260.0, 20.0}});  // x = 160 at t = 0, x = 200 at t = 2
  // Ego in the target lane at x = 200 (p = 300) at t = 2: the vehicle is there too.
  EXPECT_FALSE(f.problem.IsValid(SpaceTimeState{300.0, 0.0, 20.0, 2.0, 0.0, 0.0}));
  EXPECT_TRUE(f.problem.IsValid(SpaceTimeState{300.0, 0.0, 20.0, 0.2, 0.0, 0.0}));  // 36 m ahead
  // 20 m ahead at t = 1: no overlap, but within its time headway.
  EXPECT_FALSE(f.problem.IsValid(SpaceTimeState{300.0, 0.0, 20.0, 1.0, 0.0, 0.0}));
  EXPECT_TRUE(f.problem.IsValid(SpaceTimeState{300.0, -kLaneWidth, 20.0, 2.0, 0.0, 0.0}));
  // Overlapping at t = 0 is the present, not a decision.
  EXPECT_TRUE(f.problem.IsValid(SpaceTimeState{260.0, 0.0, 20.0, 0.0, 0.0, 0.0}));
  EXPECT_FALSE(f.problem.IsValid(SpaceTimeState{260.0, 0.0, 20.0, 0.2, 0.0, 0.0}));
  // Off the road, and beyond the horizon.
  EXPECT_FALSE(f.problem.IsValid(SpaceTimeState{300.0, 1.5, 20.0, 1.0, 0.0, 0.0}));
  EXPECT_FALSE(f.problem.IsValid(SpaceTimeState{600.0, 0.0, 20.0, 10.4, 0.0, 0.0}));
}

TEST(SpaceTimeMergeProblemTest, GoalNeedsTheLaneCentreAStraightHeadingTimeAndASafeFuture) {
  const ModelFixture f({Agent{1, 1, 300.0, 35.0}});  // fast vehicle from behind
  const ModelFixture empty({});
  const SpaceTimeState centred{420.0, 0.2, 25.0, 3.0, 0.0, 0.01};
  EXPECT_TRUE(empty.problem.InGoal(centred));
  double distance = -1.0;
  EXPECT_FALSE(empty.problem.InGoal(SpaceTimeState{420.0, -1.0, 25.0, 3.0, 0.0, 0.0}, &distance));
  EXPECT_GT(distance, 0.0);
  EXPECT_FALSE(empty.problem.InGoal(SpaceTimeState{420.0, 0.0, 25.0, 3.0, 0.0, 0.05}));
  EXPECT_FALSE(empty.problem.InGoal(SpaceTimeState{420.0, 0.0, 25.0, 2.0, 0.0, 0.0}));
  // At t = 3 the vehicle at 35 m/s is 15.5 m behind the ego (bumper to bumper; p = 405 vs 425):
  // holding 25 m/s, the ego is caught up within the terminal check.
  EXPECT_FALSE(f.problem.InGoal(SpaceTimeState{425.0, 0.0, 25.0, 3.0, 0.0, 0.0}, &distance));
  EXPECT_GT(distance, 0.0);
  EXPECT_LE(distance, 1.0);
  EXPECT_TRUE(empty.problem.InGoal(SpaceTimeState{425.0, 0.0, 25.0, 3.0, 0.0, 0.0}, &distance));
  EXPECT_EQ(distance, 0.0);
}

TEST(SpaceTimeMergeProblemTest, MotionCostPrefersTheCentreDesiredSpeedAndSmoothControls) {
  const ModelFixture f({});
  const SpaceTimeState a{300.0, 0.0, 27.8, 0.0, 0.0, 0.0};
  const SpaceTimeState cruise = f.problem.Propagate(a, EgoControl{0.0, 0.0}, 1.0);
  EXPECT_NEAR(f.problem.MotionCost(a, cruise), 0.0, 1e-12);
  SpaceTimeState off = a;
  off.d = -3.0;
  EXPECT_NEAR(f.problem.MotionCost(off, f.problem.Propagate(off, EgoControl{0.0, 0.0}, 1.0)),
              f.params.w_lateral * 3.0, 1e-9);
  const SpaceTimeState jerky = f.problem.Propagate(a, EgoControl{2.0, 0.0}, 1.0);
  const SpaceTimeState steer = f.problem.Propagate(a, EgoControl{0.0, 0.05}, 1.0);
  EXPECT_GT(f.problem.MotionCost(a, jerky), 0.0);
  EXPECT_GT(f.problem.MotionCost(a, steer), 0.0);
  // Twice as long at the same offset costs twice as much (additive in time).
  EXPECT_NEAR(f.problem.MotionCost(off, f.problem.Propagate(off, EgoControl{0.0, 0.0}, 2.0)),
              2.0 * f.params.w_lateral * 3.0, 1e-9);
}

// ---------------------------------------------------------------- closed loop

TEST(OmplSstClosedLoopTest, MergesOnAnEmptyRoadWithinTheDashedPartAndCentres) {
  const Road road = OnRamp();
  ClosedLoop loop(road, EgoState{45.0, 0.0, 20.0, 0});
  loop.RunFor(15.0);
  EXPECT_EQ(loop.ego().lane, 1);
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);
  ASSERT_FALSE(std::isnan(loop.switch_p()));
  EXPECT_GT(loop.switch_p(), kDashedFrom);
  EXPECT_LT(loop.switch_p(), 160.0);  // an early merge is cheaper than a late one
  EXPECT_LT(std::abs(loop.ego().d), 0.8);
  int fallbacks = 0;
  for (const CallRecord& call : loop.calls()) {
    fallbacks += Stat(call.result, "fallback") == 1.0;
    EXPECT_EQ(Stat(call.result, "time_limited"), 0.0);
    EXPECT_EQ(Stat(call.result, "nodes_sampled"), 1500.0);
  }
  EXPECT_EQ(fallbacks, 0);
}

TEST(OmplSstClosedLoopTest, MergesPastAVehicleAlongsideWithoutTouchingIt) {
  const Road road = OnRamp();
  ClosedLoop loop(road, EgoState{60.0, 0.0, 22.0, 0});
  loop.agents.push_back(Agent{7, 1, 60.0 - kTargetStartX, 22.0});  // alongside, same speed
  loop.RunFor(14.0);
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);
  EXPECT_EQ(loop.ego().lane, 1);
  EXPECT_LT(loop.switch_p(), kMergeLength);
  // Ahead of it or behind it (both are fine), never beside it.
  EXPECT_GT(std::abs(loop.ego_x() - loop.AgentX(0)), 0.5 * (4.5 + kEgoLength));
}

// Issue 16: with no goal-reaching plan the planner executes the safest plan it knows (here the
// rule seed keeping the lane, then its own continuations), not blind braking.
TEST(OmplSstClosedLoopTest, FallsBackToTheSafestPlanInLaneWhenTheTargetLaneIsBlocked) {
  const Road road = OnRamp();
  ClosedLoop loop(road, EgoState{150.0, 0.0, 15.0, 0});
  int id = 0;  // a standing queue over the whole target lane
  for (double p = 2.0; p < road.lane(1).length() - 2.0; p += 4.5 + 1.5) {
    loop.agents.push_back(Agent{id++, 1, p, 0.0});
  }
  const CallRecord& first = loop.Step();
  EXPECT_EQ(Stat(first.result, "fallback"), 1.0);
  EXPECT_EQ(Stat(first.result, "plan_found"), 0.0);
  EXPECT_EQ(Stat(first.result, "solution_found"), 0.0);
  EXPECT_TRUE(std::isnan(Stat(first.result, "solution_cost")));
  EXPECT_EQ(Stat(first.result, "plan_source"), 2.0);  // no warm start yet: a rule seed
  // Valid over the whole horizon, and gentle braking after it stays clear for the terminal check.
  const SpaceTimeMergeParams model;
  EXPECT_GE(Stat(first.result, "fallback_safe_s"), model.horizon_s + model.terminal_check - 1e-9);
  EXPECT_EQ(first.result.control.dtheta, 0.0);  // centred: keeps the lane
  EXPECT_FALSE(first.result.predicted_trajectory.empty());
  loop.RunFor(30.0);
  for (const CallRecord& call : loop.calls()) {
    EXPECT_EQ(Stat(call.result, "fallback"), 1.0) << "t = " << call.t;
    EXPECT_NE(Stat(call.result, "plan_source"), 3.0) << "t = " << call.t;  // never blind braking
    // Always able to stop (at the vehicle limit) before the merge lane narrows below the car.
    const double front = call.ego.p + 0.5 * kEgoLength;
    double usable = front;
    while (usable < kMergeLength && road.lane(0).Width(usable) >= kEgoWidth + 0.3) usable += 0.5;
    EXPECT_LE(call.ego.v * call.ego.v / (2.0 * 4.0), usable - front + 1e-6)
        << "t = " << call.t << " p = " << call.ego.p << " v = " << call.ego.v;
  }
  EXPECT_EQ(Stat(loop.calls().back().result, "failure_rate"), 1.0);
  EXPECT_EQ(loop.ego().lane, 0);
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);  // includes passing the merge lane's end
}

// Braking stays the last resort: a vehicle closing in from behind in the merge lane makes every
// plan (SST's, the seeds') invalid within the first period.
TEST(OmplSstClosedLoopTest, BrakesInLaneOnlyWhenNoPlanIsValidForAPeriod) {
  const Road road = OnRamp();
  OmplSstPlanner planner(TestParams());
  planner.Reset(5, Context(road));
  const std::vector<Agent> agents = {Agent{1, 0, 140.0, 30.0}};  // 5.5 m behind, 15 m/s faster
  const PlanResult result = planner.Plan(
      ObserveAt(road, 0.0, EgoState{150.0, 0.0, 15.0, 0}, EgoControl{}, agents, kPeriod),
      Generous());
  EXPECT_EQ(Stat(result, "fallback"), 1.0);
  EXPECT_EQ(Stat(result, "plan_found"), 0.0);
  EXPECT_EQ(Stat(result, "plan_source"), 3.0);
  EXPECT_GE(Stat(result, "rule_seeds"), 1.0);
  EXPECT_TRUE(std::isnan(Stat(result, "fallback_safe_s")));
  EXPECT_TRUE(std::isnan(Stat(result, "plan_duration_s")));
  EXPECT_LE(result.control.a, -OmplSstParams{}.fallback_decel);
  EXPECT_EQ(result.control.dtheta, 0.0);
  EXPECT_TRUE(result.predicted_trajectory.empty());
}

// ---------------------------------------------------------------- seeding and warm start

std::vector<CallRecord> RunSeeded(std::uint64_t seed) {
  const Road road = OnRamp();
  ClosedLoop loop(road, EgoState{60.0, 0.0, 22.0, 0}, TestParams(), seed);
  loop.agents.push_back(Agent{7, 1, 40.0 - kTargetStartX, 24.0});
  loop.agents.push_back(Agent{8, 1, 110.0 - kTargetStartX, 22.0});
  loop.RunFor(5.0);
  return loop.calls();
}

TEST(OmplSstSeedingTest, TheSameSeedGivesTheSameTrajectoryWhateverRanBefore) {
  const std::vector<CallRecord> first = RunSeeded(11);
  RunSeeded(12);  // another run in between draws from OMPL's global seed sequence
  const std::vector<CallRecord> again = RunSeeded(11);
  const std::vector<CallRecord> other = RunSeeded(13);
  ASSERT_EQ(first.size(), again.size());
  bool differs = false;
  for (std::size_t i = 0; i < first.size(); ++i) {
    EXPECT_EQ(first[i].result.control.a, again[i].result.control.a) << "call " << i;
    EXPECT_EQ(first[i].result.control.dtheta, again[i].result.control.dtheta) << "call " << i;
    EXPECT_EQ(first[i].ego.p, again[i].ego.p);
    ASSERT_EQ(first[i].result.predicted_trajectory.size(),
              again[i].result.predicted_trajectory.size());
    for (std::size_t j = 0; j < first[i].result.predicted_trajectory.size(); ++j) {
      EXPECT_EQ(first[i].result.predicted_trajectory[j].x,
                again[i].result.predicted_trajectory[j].x);
      EXPECT_EQ(first[i].result.predicted_trajectory[j].y,
                again[i].result.predicted_trajectory[j].y);
    }
    EXPECT_EQ(first[i].result.stats, again[i].result.stats);  // (NaN-free: absent, not NaN)
    differs = differs || first[i].result.control.a != other[i].result.control.a ||
              first[i].result.control.dtheta != other[i].result.control.dtheta;
  }
  EXPECT_TRUE(differs) << "another seed should sample other controls";
}

TEST(OmplSstWarmStartTest, ThePreviousPlanCarriesOnWhenTheSearchHasNoTime) {
  const Road road = OnRamp();
  const std::vector<Agent> agents = {Agent{1, 1, 250.0, 20.0}};
  for (const bool warm : {true, false}) {
    OmplSstParams params = TestParams();
    params.warm_start = warm;
    params.rule_seeds = false;  // the warm start alone (the seeds would plan here too)
    OmplSstPlanner planner(params);
    planner.Reset(3, Context(road));
    EgoState ego{60.0, 0.0, 20.0, 0};
    const PlanResult first =
        planner.Plan(ObserveAt(road, 0.0, ego, EgoControl{}, agents, kPeriod), Generous());
    ASSERT_EQ(Stat(first, "fallback"), 0.0);
    ASSERT_GE(first.predicted_trajectory.size(), 2u);
    // Execute the first control for one period, move the vehicle, and replan with no time.
    for (int k = 0; k < 25; ++k) ego = StepEgo(road, ego, first.control, kSimStep);
    std::vector<Agent> moved = agents;
    moved[0].p += 20.0 * kPeriod;
    const PlanResult second = planner.Plan(ObserveAt(road, 1.0, ego, first.control, moved, kPeriod),
                                           PlanningBudget{1e-6});
    EXPECT_EQ(Stat(second, "time_limited"), 1.0);
    EXPECT_EQ(Stat(second, "solution_found"), 0.0);
    EXPECT_EQ(Stat(second, "warm_start_used"), warm ? 1.0 : 0.0);
    EXPECT_EQ(Stat(second, "fallback"), warm ? 0.0 : 1.0);
    if (warm) {
      // The continued plan starts where the first one predicted the ego to be after a period.
      const PlannedPoint& predicted = first.predicted_trajectory[5];  // t = 1 s at 0.2 s steps
      ASSERT_NEAR(predicted.t, 1.0, 1e-9);
      EXPECT_NEAR(second.predicted_trajectory.front().x, predicted.x, 0.05);
      EXPECT_NEAR(second.predicted_trajectory.front().y, predicted.y, 0.05);
    }
  }
}

// ---------------------------------------------------------------- rule seeds and gap bias

// A dense target lane (22 m/s, a vehicle every 80 m) with the ego alongside a gap: a tiny SST
// (50 iterations) finds no way in, the rolled-out merge policy does -- in the first call and in
// every call after it, merging without touching anyone.
std::vector<Agent> DenseLane() {
  std::vector<Agent> agents;
  int id = 0;
  for (double p = 45.0; p < 900.0; p += 80.0) agents.push_back(Agent{id++, 1, p, 22.0});
  return agents;
}

OmplSstParams TinySearch(bool rule_seeds) {
  OmplSstParams params = TestParams();
  params.max_iterations = 50;
  params.rule_seeds = rule_seeds;
  return params;
}

TEST(OmplSstRuleSeedTest, TheRuleSeedFindsAPlanIntoADenseLaneWhereATinySearchDoesNot) {
  const Road road = OnRamp();
  const EgoState ego{60.0, 0.0, 22.0, 0};  // target p = 160: 35 m behind one, 45 m ahead of one
  const Observation obs = ObserveAt(road, 0.0, ego, EgoControl{}, DenseLane(), kPeriod);
  OmplSstPlanner alone(TinySearch(false));
  alone.Reset(7, Context(road));
  const PlanResult sst = alone.Plan(obs, Generous());
  ASSERT_EQ(Stat(sst, "time_limited"), 0.0);
  EXPECT_EQ(Stat(sst, "nodes_sampled"), 50.0);
  EXPECT_EQ(Stat(sst, "solution_found"), 0.0);
  EXPECT_EQ(Stat(sst, "plan_found"), 0.0);

  OmplSstPlanner seeded(TinySearch(true));
  seeded.Reset(7, Context(road));
  const PlanResult result = seeded.Plan(obs, Generous());
  EXPECT_EQ(Stat(result, "solution_found"), 0.0);
  EXPECT_EQ(Stat(result, "plan_found"), 1.0);
  EXPECT_EQ(Stat(result, "fallback"), 0.0);
  EXPECT_EQ(Stat(result, "plan_source"), 2.0);
  EXPECT_GE(Stat(result, "rule_seeds_valid"), 1.0);
  EXPECT_GE(Stat(result, "reachable_gaps"), 1.0);
  EXPECT_TRUE(std::isfinite(Stat(result, "solution_cost")));
  EXPECT_GE(Stat(result, "plan_duration_s"), SpaceTimeMergeParams{}.min_plan_duration);
  EXPECT_GT(result.control.dtheta, 0.0);  // the change starts now, towards the target lane
  EXPECT_EQ(Stat(result, "failure_rate"), 0.0);
  // The executed plan's prediction ends in the target lane (y > 0), centred.
  ASSERT_FALSE(result.predicted_trajectory.empty());
  EXPECT_NEAR(result.predicted_trajectory.back().y, 0.5 * kLaneWidth, 0.5);

  ClosedLoop loop(road, ego, TinySearch(true));
  loop.agents = DenseLane();
  loop.RunFor(12.0);
  EXPECT_EQ(loop.ego().lane, 1);
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);
  for (const CallRecord& call : loop.calls()) {
    EXPECT_EQ(Stat(call.result, "plan_found"), 1.0) << "t = " << call.t;
  }
  EXPECT_EQ(Stat(loop.calls().back().result, "failure_rate"), 0.0);
}

// The goal bias grows the tree towards the open gaps: with a small iteration cap (and no seeds)
// more calls find a goal-reaching plan than with uniform sampling. Deterministic (seeded).
TEST(OmplSstGapBiasTest, BiasedSamplingFindsMorePlansIntoDenseTrafficThanUniformSampling) {
  const Road road = OnRamp();
  const auto plans_found = [&](double bias) {
    int found = 0;
    for (const double spacing : {70.0, 80.0, 90.0}) {
      for (const double offset : {0.0, 20.0, 40.0, 60.0}) {
        std::vector<Agent> agents;
        int id = 0;
        for (double p = 5.0 + offset; p < 900.0; p += spacing) {
          agents.push_back(Agent{id++, 1, p, 22.0});
        }
        for (const std::uint64_t seed : {1u, 2u}) {
          OmplSstParams params = TestParams();
          params.max_iterations = 500;
          params.rule_seeds = false;
          params.gap_bias_probability = bias;
          OmplSstPlanner planner(params);
          planner.Reset(seed, Context(road));
          const PlanResult result = planner.Plan(
              ObserveAt(road, 0.0, EgoState{60.0, 0.0, 22.0, 0}, EgoControl{}, agents, kPeriod),
              Generous());
          EXPECT_EQ(Stat(result, "time_limited"), 0.0);
          found += Stat(result, "plan_found") == 1.0 ? 1 : 0;
        }
      }
    }
    return found;
  };
  const int uniform = plans_found(0.0);
  const int biased = plans_found(0.3);
  EXPECT_GT(biased, uniform) << "biased " << biased << ", uniform " << uniform << " of 24";
}

// ---------------------------------------------------------------- failure rate

TEST(OmplSstFailureRateTest, CountsCallsWithoutAGoalReachingPlanSinceReset) {
  const Road road = OnRamp();
  std::vector<Agent> queue;  // a standing queue over the whole target lane: no plan
  int id = 0;
  for (double p = 2.0; p < road.lane(1).length() - 2.0; p += 4.5 + 1.5) {
    queue.push_back(Agent{id++, 1, p, 0.0});
  }
  OmplSstPlanner planner(TestParams());
  planner.Reset(3, Context(road));
  const auto call = [&](double t, const std::vector<Agent>& agents) {
    return planner.Plan(
        ObserveAt(road, t, EgoState{60.0, 0.0, 20.0, 0}, EgoControl{}, agents, kPeriod),
        Generous());
  };
  const PlanResult free_road = call(0.0, {});
  EXPECT_EQ(Stat(free_road, "plan_found"), 1.0);
  EXPECT_EQ(Stat(free_road, "failure_rate"), 0.0);
  const PlanResult blocked = call(1.0, queue);
  EXPECT_EQ(Stat(blocked, "plan_found"), 0.0);
  EXPECT_EQ(Stat(blocked, "fallback"), 1.0);
  EXPECT_DOUBLE_EQ(Stat(blocked, "failure_rate"), 1.0 / 2.0);
  EXPECT_DOUBLE_EQ(Stat(call(2.0, queue), "failure_rate"), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(Stat(call(3.0, {}), "failure_rate"), 2.0 / 4.0);
  // A new run starts counting afresh.
  planner.Reset(3, Context(road));
  EXPECT_EQ(Stat(call(0.0, queue), "failure_rate"), 1.0);
  EXPECT_EQ(Stat(call(1.0, {}), "failure_rate"), 0.5);
}

}  // namespace
}  // namespace merge
