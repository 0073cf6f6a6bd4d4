// The MPC baseline (planners/mpc/mpc_planner.h): the cost's automatic-differentiation gradient
// against finite differences (ceres::GradientChecker, through mpc::CheckMpcCostGradient so Ceres
// stays private to the planner), the strict params, and the planner in closed loop on a
// hand-made on-ramp: the ego is integrated with the paper's Frenet model (StepEgo) holding each
// control for the control period, other vehicles drive at constant speed along their lane and are
// observed exactly, collisions and road bounds are checked at every 25 Hz step.

#include "planners/mpc/mpc_planner.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "models/collision.h"
#include "models/vehicle_models.h"
#include "planners/mpc/mpc_problem.h"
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

// Closed loop of the MPC on `road` (target lane 1), zero-order hold of the controls.
class ClosedLoop : public testing::ClosedLoopHarness {
 public:
  ClosedLoop(const Road& road, EgoState ego, double period, MpcParams params = {})
      : ClosedLoopHarness(std::make_unique<MpcPlanner>(params), road, ego, {.period_s = period}) {}
};

// The stat `key` of `result` (NaN if not reported); fails for a key MpcPlanner does not declare.
double Stat(const PlanResult& result, const std::string& key) {
  return testing::StatOf<MpcPlanner>(result, key);
}

// ---------------------------------------------------------------- the cost's gradient

// A hand-made problem in which every kind of term is active somewhere: the ego on a curved
// source lane 3.75 m right of the target, below v_des (linear speed term), an obstacle inside its
// super-ellipse, a violated slot window, a heading offset between the lanes, a nearby deadline.
mpc::MpcProblem GradientTestProblem() {
  mpc::MpcProblem problem;
  problem.p0 = 100.0;
  problem.d0 = -3.6;
  problem.v0 = 18.0;
  problem.a_held = 0.3;
  problem.dtheta_held = 0.01;
  problem.ego_length = 4.5;
  problem.ego_width = 1.9;
  for (int j = 0; j < 8; ++j) problem.knot_durations.push_back(j == 0 ? 1.0 : 0.5);
  double t = 0.0;
  for (int j = 0; j < 8; ++j) {
    const int n = j == 0 ? 4 : 2;
    for (int k = 0; k < n; ++k) {
      t += problem.knot_durations[j] / n;
      problem.steps.push_back(mpc::HorizonStep{j, problem.knot_durations[j] / n, t});
    }
  }
  mpc::Corridor& c = problem.corridor;
  c.has_source = true;
  for (mpc::LinearTable* table : {&c.kappa, &c.half_width, &c.right_bound, &c.left_bound,
                                  &c.source_centre, &c.dpsi, &c.source_p}) {
    table->p0 = 0.0;
    table->step = 1.0;
    table->values.resize(400);
  }
  for (int i = 0; i < 400; ++i) {
    c.kappa.values[i] = 0.002 * std::sin(0.013 * i);
    c.half_width.values[i] = 1.875 + 0.0005 * i;
    c.right_bound.values[i] = -4.3 + 0.004 * std::max(0, i - 150);  // close: active at first
    c.left_bound.values[i] = 5.625;
    c.source_centre.values[i] = -3.75 + 0.002 * std::max(0, i - 150);
    c.dpsi.values[i] = 0.01 * std::cos(0.02 * i);
    c.source_p.values[i] = i - 44.0;
  }
  c.source_length = 300.0;
  c.source_end_p = 344.0;
  c.change_from_p = 140.0;  // the ego's edge crosses the boundary before this
  c.deadline_p = 125.0;     // and its front passes this before it is in the target lane
  problem.slot_lo.assign(problem.steps.size(), -1e9);
  problem.slot_hi.assign(problem.steps.size(), 1e9);
  for (std::size_t k = 0; k < problem.steps.size(); ++k) {
    problem.slot_lo[k] = 120.0 + 20.0 * problem.steps[k].t_end;  // ahead of the ego: violated
    problem.slot_hi[k] = 170.0 + 20.0 * problem.steps[k].t_end;
    // A vehicle on the target lane just ahead of the ego, and one far away (inactive).
    problem.obstacles.push_back(
        mpc::ObstacleSample{static_cast<int>(k), 0, 109.0 + 17.5 * problem.steps[k].t_end,
                            -0.4, 17.5, 4.6, 1.8});
    problem.obstacles.push_back(
        mpc::ObstacleSample{static_cast<int>(k), 1, 400.0, 3.75, 30.0, 4.6, 1.8});
  }
  return problem;
}

TEST(MpcCostTest, AutomaticDerivativesMatchFiniteDifferences) {
  const mpc::MpcProblem problem = GradientTestProblem();
  ASSERT_TRUE(problem.IsConsistent());
  std::vector<double> a, dtheta;
  for (int j = 0; j < problem.num_knots(); ++j) {
    a.push_back(0.4 - 0.15 * j);
    dtheta.push_back(0.03 + 0.004 * j);
  }
  // Every kind of penalty is active at this point (or the check would not cover it).
  std::vector<double> residuals(problem.NumResiduals());
  problem.Evaluate(a.data(), dtheta.data(), residuals.data());
  const int per_step = mpc::MpcProblem::kResidualsPerStep;
  const auto active = [&](int term) {
    for (std::size_t k = 0; k < problem.steps.size(); ++k) {
      int index = static_cast<int>(k) * per_step + term;
      // Obstacle residuals are interleaved: two per step before every later step's block.
      index += 2 * static_cast<int>(k);
      if (std::abs(residuals[index]) > 1e-6) return true;
    }
    return false;
  };
  for (int term = 0; term < per_step; ++term) {
    if (term == 9) continue;  // left bound: inactive by construction
    EXPECT_TRUE(active(term)) << "term " << term;
  }
  const mpc::GradientCheckReport report =
      mpc::CheckMpcCostGradient(problem, a, dtheta, 1e-3);
  EXPECT_TRUE(report.ok) << report.log;
  EXPECT_LT(report.max_relative_error, 1e-3);
}

TEST(MpcCostTest, RolloutMatchesTheSimulatorsFrenetModelOnAStraightLane) {
  // Straight lanes, no obstacles: the merge-frame rollout must agree with StepEgo integrated
  // finely (d measured from the target lane).
  const Road road = OnRamp();
  mpc::MpcProblem problem = GradientTestProblem();
  for (mpc::LinearTable* table : {&problem.corridor.kappa, &problem.corridor.dpsi}) {
    std::fill(table->values.begin(), table->values.end(), 0.0);
  }
  std::fill(problem.corridor.half_width.values.begin(), problem.corridor.half_width.values.end(),
            0.5 * kLaneWidth);
  problem.p0 = 60.0 - kTargetStartX;
  problem.d0 = -kLaneWidth;
  problem.v0 = 20.0;
  std::vector<double> a(problem.num_knots(), 0.5), dtheta(problem.num_knots(), 0.04);
  a[3] = -1.0;
  dtheta[5] = -0.02;
  std::vector<double> p(problem.steps.size()), d(problem.steps.size()), v(problem.steps.size());
  problem.Rollout(a.data(), dtheta.data(), p.data(), d.data(), v.data());

  EgoState s{60.0, 0.0, 20.0, 0};
  double t = 0.0;
  std::size_t k = 0;
  for (int j = 0; j < problem.num_knots(); ++j) {
    const int n = static_cast<int>(std::lround(problem.knot_durations[j] / 0.001));
    for (int i = 0; i < n; ++i) {
      s = StepEgo(road, s, EgoControl{a[j], dtheta[j]}, 0.001);
      t += 0.001;
      if (k < problem.steps.size() && std::abs(t - problem.steps[k].t_end) < 5e-4) {
        const LanePoint in_target = s.lane == 1 ? LanePoint{s.p, s.d}
                                                : road.MapToLane(s.lane, s.p, s.d, 1);
        EXPECT_NEAR(p[k], in_target.p, 0.02) << "t = " << t;
        EXPECT_NEAR(d[k], in_target.d, 0.02) << "t = " << t;
        EXPECT_NEAR(v[k], s.v, 1e-6) << "t = " << t;
        ++k;
      }
    }
  }
  EXPECT_EQ(k, problem.steps.size());
}

// ---------------------------------------------------------------- params

TEST(MpcParamsTest, DefaultsAreThePapersWeightsAndValid) {
  const MpcParams params;
  EXPECT_TRUE(params.IsValid());
  EXPECT_EQ(params.r_acc, 100.0);
  EXPECT_EQ(params.r_steer_per_deg2, 10.0);
  EXPECT_EQ(params.r_vel, 100.0);
  EXPECT_EQ(params.r_center, 500.0);
  EXPECT_EQ(params.r_cst, 1000.0);
  EXPECT_EQ(params.r_end, 10000.0);
  EXPECT_EQ(params.r_dist, 500.0);
  EXPECT_EQ(params.v_des, 27.8);
  EXPECT_EQ(params.horizon_s, 8.0);
  EXPECT_EQ(params.knot_s, 0.5);
}

TEST(MpcParamsTest, ReadsParamsStrictly) {
  const MpcParams read = yaml::LoadYamlString<MpcParams>(
      "horizon_s: 6\nknot_s: 0.25\nprediction: idm\ndtheta_max_deg: 3\nmax_gaps: 2\n");
  EXPECT_EQ(read.horizon_s, 6.0);
  EXPECT_EQ(read.knot_s, 0.25);
  EXPECT_EQ(read.prediction, MpcPrediction::kIdm);
  EXPECT_NEAR(read.dtheta_max, 3.0 * kPi / 180.0, 1e-12);
  EXPECT_EQ(read.max_gaps, 2);
  EXPECT_THROW(yaml::LoadYamlString<MpcParams>("horizon: 6\n"), yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<MpcParams>("prediction: magic\n"), yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<MpcParams>("knot_s: -1\n"), yaml::YamlError);
  MpcParams bad;
  bad.knot_s = 10.0;  // longer than the horizon
  EXPECT_FALSE(bad.IsValid());
  EXPECT_THROW(MpcPlanner{bad}, std::invalid_argument);
}

TEST(MpcParamsTest, IsRegistered) {
  EXPECT_EQ(CreatePlanner("mpc", yaml::RawNode{})->type(), "mpc");
}

// ---------------------------------------------------------------- closed loop

TEST(MpcClosedLoopTest, OnAnEmptyRoadReachesDesiredSpeedAndChangesLane) {
  const Road road = OnRamp();
  ClosedLoop loop(road, EgoState{10.0, 0.0, 18.0, 0}, 0.5);
  loop.RunFor(40.0);

  EXPECT_EQ(loop.ego().lane, 1);
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);
  EXPECT_EQ(loop.clamps(), 0);  // Ceres' parameter bounds are the vehicle limits
  ASSERT_FALSE(std::isnan(loop.switch_time()));
  EXPECT_GT(loop.switch_p_on_merge_lane(), kDashedFrom);  // not across the solid line
  EXPECT_LT(loop.switch_p_on_merge_lane(), kMergeLength - kTaper);
  EXPECT_NEAR(loop.ego().d, 0.0, 0.1);
  EXPECT_NEAR(loop.ego().v, 27.8, 0.5);
  // After the first call the shifted previous solution is usually the best initial guess.
  int warm = 0;
  for (const CallRecord& call : loop.calls()) warm += Stat(call.result, "warm_started") == 1.0;
  EXPECT_EQ(Stat(loop.calls().front().result, "warm_started"), 0.0);
  EXPECT_GT(warm, static_cast<int>(loop.calls().size()) / 2);
  for (const CallRecord& call : loop.calls()) {
    EXPECT_EQ(call.result.status, PlanStatus::kOk) << "t = " << call.t;
    EXPECT_EQ(Stat(call.result, "collision_free"), 1.0) << "t = " << call.t;
    EXPECT_GE(Stat(call.result, "iterations"), 1.0) << "t = " << call.t;
    EXPECT_TRUE(std::isfinite(Stat(call.result, "final_cost"))) << "t = " << call.t;
    EXPECT_LE(Stat(call.result, "final_cost"), Stat(call.result, "initial_cost"));
    EXPECT_FALSE(call.result.predicted_trajectory.empty());
  }
}

class AlongsideTest : public ::testing::TestWithParam<MpcPrediction> {};

TEST_P(AlongsideTest, WaitsWhileAVehicleIsAlongsideThenMergesWithoutCollision) {
  const Road road = OnRamp();
  MpcParams params;
  params.prediction = GetParam();
  ClosedLoop loop(road, EgoState{60.0, 0.0, 22.0, 0}, 0.5, params);
  // Target-lane vehicle exactly alongside (same x), same speed.
  loop.agents.push_back(Agent{7, 1, 60.0 - kTargetStartX, 22.0});
  bool waited = false;
  while (loop.t() < 30.0) {
    const bool alongside =
        std::abs(loop.AgentX(0) - loop.ego_x()) < 0.5 * (4.5 + kEgoLength) + 2.0;
    const int lane_before = loop.ego().lane;
    const CallRecord& call = loop.Step();
    if (alongside) {
      waited = true;
      EXPECT_EQ(lane_before, 0) << "t = " << call.t;
      // Its rectangle stays out of the target lane while the vehicle is beside it.
      EXPECT_LT(call.ego.d + 0.5 * kEgoWidth, 0.5 * kLaneWidth) << "t = " << call.t;
    }
  }
  EXPECT_TRUE(waited);
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);
  EXPECT_EQ(loop.ego().lane, 1);
  EXPECT_LT(loop.switch_p_on_merge_lane(), kMergeLength - kTaper);
  // Merged clear of the vehicle: ahead of or behind it by more than the two half lengths.
  EXPECT_GT(std::abs(loop.AgentX(0) - loop.ego_x()), 0.5 * (4.5 + kEgoLength) + 2.0);
}

}  // namespace

// GoogleTest prints the parameter by name (ADL finds it in MpcPrediction's namespace).
void PrintTo(MpcPrediction prediction, std::ostream* out) {
  *out << (prediction == MpcPrediction::kIdm ? "idm" : "constant_velocity");
}

namespace {

INSTANTIATE_TEST_SUITE_P(Predictions, AlongsideTest,
                         ::testing::Values(MpcPrediction::kConstantVelocity, MpcPrediction::kIdm),
                         [](const auto& info) {
                           return info.param == MpcPrediction::kIdm ? std::string("idm")
                                                                    : std::string("cv");
                         });

TEST(MpcClosedLoopTest, WaitsOnTheMergeLaneWithoutRunningOutOfItWhenThereIsNoGap) {
  const Road road = OnRamp();
  ClosedLoop loop(road, EgoState{20.0, 0.0, 25.0, 0}, 0.5);
  // A standing queue over the whole target lane, 1.5 m bumper to bumper.
  int id = 0;
  for (double p = 2.0; p < road.lane(1).length() - 2.0; p += 4.5 + 1.5) {
    loop.agents.push_back(Agent{id++, 1, p, 0.0});
  }
  loop.RunFor(30.0);
  // The paper's r_change (R_end's p / l and 1 / t_left) makes progress on the merge lane costly
  // while no merge is possible: the ego slows to a crawl well before the end and never enters
  // the target lane.
  EXPECT_EQ(loop.ego().lane, 0);
  EXPECT_TRUE(std::isnan(loop.switch_time()));
  EXPECT_LT(loop.ego().v, 2.0);
  EXPECT_EQ(loop.collisions(), 0);
  EXPECT_EQ(loop.off_road_steps(), 0);
  const double front = loop.ego().p + 0.5 * kEgoLength;
  EXPECT_LT(front, kMergeLength - kTaper);
  for (const CallRecord& call : loop.calls()) {
    // Its rectangle never reaches into the target lane.
    EXPECT_LT(call.ego.d + 0.5 * kEgoWidth, 0.5 * kLaneWidth) << "t = " << call.t;
  }
}

TEST(MpcClosedLoopTest, SameObservationsGiveTheSameControlsAfterReset) {
  const Road road = OnRamp();
  ScenarioContext context;
  context.road = &road;
  context.target_lane = 1;
  context.control_period = 0.5;
  std::vector<Agent> agents = {Agent{1, 1, 150.0, 24.0}, Agent{2, 1, 200.0, 23.0}};
  const Observation first = ObserveAt(road, 0.0, EgoState{80.0, 0.0, 21.0, 0}, {}, agents, 0.5);
  const Observation second =
      ObserveAt(road, 0.5, EgoState{90.5, 0.1, 21.2, 0}, {0.4, 0.02}, agents, 0.5);
  MpcPlanner planner;
  planner.Reset(1, context);
  const EgoControl a1 = planner.Plan(first, PlanningBudget{500.0}).control;
  const PlanResult warm = planner.Plan(second, PlanningBudget{500.0});
  planner.Reset(1, context);
  const EgoControl b1 = planner.Plan(first, PlanningBudget{500.0}).control;
  const EgoControl b2 = planner.Plan(second, PlanningBudget{500.0}).control;
  EXPECT_EQ(a1.a, b1.a);
  EXPECT_EQ(a1.dtheta, b1.dtheta);
  EXPECT_EQ(warm.control.a, b2.a);
  EXPECT_EQ(warm.control.dtheta, b2.dtheta);
}

}  // namespace
}  // namespace merge
