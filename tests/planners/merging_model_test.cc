// Tests of the pomdp_abt planner's POMDP model (planners/pomdp_abt/merging_model.h) against the
// paper's equations and against the exact geometry / model functions of models/.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "models/collision.h"
#include "models/idm.h"
#include "models/vehicle_models.h"
#include "planners/pomdp_abt/lane_tables.h"
#include "planners/pomdp_abt/merging_model.h"
#include "planners/pomdp_abt/pomdp_abt_params.h"
#include "planners/pomdp_abt/solver/random.h"
#include "planners/registry.h"
#include "scenarios/scenario.h"
#include "simulation/lane_end_guard.h"
#include "simulation/simulator.h"
#include "tests/common/on_ramp.h"
#include "utilities/yaml_fields.h"

namespace merge {
namespace {

using testing::kLaneWidth;
constexpr double kPi = 3.14159265358979323846;

// Lane 0: a 300 m merge lane that ends (left boundary y = 0); lane 1: the target lane on its
// left (x from -100 to 800, so its p = x + 100). Change 0 -> 1 allowed from p = 40 m on; lane 1
// has lane 0 on its right over [100, 400].
Road OnRamp() {
  return testing::OnRamp({.taper_m = 0.0,
                          .sample_step_m = 10.0,
                          .dashed_from_m = testing::kDashedFrom,
                          .target_change_allowed = true,
                          .is_onramp = true});
}

// Noise-free model parameters (Sigma = R = 0) with the paper's exact overlap test (no margin).
// The paper's IDM (one desired velocity, Table 1's) unless a test changes it.
PomdpAbtParams Deterministic() {
  PomdpAbtParams params;
  params.reward.collision_margin = 0.0;
  params.idm.v_des_from_speed = false;
  params.sigma.v_des_variance = 0.0;
  params.sigma.accel_variance = 0.0;
  params.r.position_variance = 0.0;
  params.r.velocity_variance = 0.0;
  return params;
}

VehicleMeasurement Vehicle(int id, double x, double y, double vx) {
  VehicleMeasurement m;
  m.track_id = id;
  m.position = Vec2(x, y);
  m.velocity = Vec2(vx, 0.0);
  m.heading = Vec2(1.0, 0.0);
  m.length = 4.6;
  m.width = 1.9;
  return m;
}

Observation Observe(const Road& road, const EgoState& ego, std::vector<VehicleMeasurement> others) {
  Observation obs;
  obs.ego.state = ego;
  obs.ego.position = EgoGlobalPose(road, ego, 0.0).position;
  obs.ego.length = 4.5;
  obs.ego.width = 2.0;
  obs.others = std::move(others);
  obs.road = &road;
  obs.target_lane = 1;
  return obs;
}

class MergingModelTest : public ::testing::Test {
 protected:
  std::unique_ptr<MergingModel> Make(const PomdpAbtParams& params) {
    return std::make_unique<MergingModel>(road_, 1, 1.0, 4.5, 2.0, VehicleLimits{}, params);
  }
  // A model whose vehicle set, measurement and root are the given observation's.
  std::unique_ptr<MergingModel> MakeWith(const PomdpAbtParams& params, const Observation& obs) {
    auto model = Make(params);
    const MergeMeasurement m = model->Measure(obs);
    model->SetVehicles(m);
    model->SetMeasurement(m, 0);
    model->SetRoot(m.ego, 0.0, -1);  // no state has time -1: no root override
    return model;
  }
  static int ActionIndex(const MergingModel& model, double a, double dtheta_deg) {
    for (int i = 0; i < model.NumActions(); ++i) {
      if (model.action(i).a == a &&
          std::abs(model.action(i).dtheta - yaml::DegreesToRadians(dtheta_deg)) < 1e-12) {
        return i;
      }
    }
    ADD_FAILURE() << "no action " << a << ", " << dtheta_deg;
    return 0;
  }
  const Road road_ = OnRamp();
};

// ---- Geometry tables --------------------------------------------------------------------------

TEST_F(MergingModelTest, LaneTablesAgreeWithTheRoadsNeighbourQueries) {
  const LaneTables tables(road_);
  for (int lane = 0; lane < 2; ++lane) {
    for (double p = -5.0; p <= 900.0; p += 0.25) {
      for (Side side : {Side::kLeft, Side::kRight}) {
        EXPECT_EQ(tables.ChangeTarget(lane, side, p),
                  road_.ChangeTargetAt(lane, side, p).value_or(-1))
            << lane << " " << p;
        EXPECT_EQ(tables.HasNeighbor(lane, side, p), road_.NeighborAt(lane, side, p).has_value());
      }
    }
  }
}

TEST_F(MergingModelTest, LaneTableMapAgreesWithTheExactProjection) {
  const LaneTables tables(road_);
  for (double p = 0.0; p <= 300.0; p += 7.3) {
    for (double d = -2.0; d <= 4.0; d += 0.5) {
      const LanePoint exact = road_.MapToLane(0, p, d, 1);
      const LanePoint fast = tables.Map(0, p, d, 1);
      EXPECT_NEAR(fast.p, exact.p, 1e-6);
      EXPECT_NEAR(fast.d, exact.d, 1e-6);
    }
  }
  EXPECT_NEAR(tables.Map(0, 100.0, 1.0, 1).p, 200.0, 1e-6);
  EXPECT_NEAR(tables.Map(0, 100.0, 1.0, 1).d, 1.0 - kLaneWidth, 1e-6);
}

TEST(LaneTablesOnScenarioRoadTest, MapAgreesWithTheExactProjectionOnCurvedLanes) {
  const ScenarioSpec spec =
      LoadScenario(std::string(MERGE_SOURCE_DIR) + "/configs/scenarios/scenario1.yaml");
  const auto scenario = LoadedScenario::Load(spec);
  const Road& road = scenario->road();
  const LaneTables tables(road);
  const int from = scenario->start_lane();
  const int to = scenario->target_lane();
  int checked = 0;
  for (const NeighborInterval& interval : road.neighbors(from)) {
    if (interval.neighbor != to) continue;
    for (double p = interval.from_p; p <= interval.to_p; p += 3.1) {
      for (double d : {-1.5, 0.0, 1.0, 2.5}) {
        const LanePoint exact = road.MapToLane(from, p, d, to);
        const LanePoint fast = tables.Map(from, p, d, to);
        EXPECT_NEAR(fast.p, exact.p, 1e-3) << p << " " << d;
        EXPECT_NEAR(fast.d, exact.d, 1e-3) << p << " " << d;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 100);
}

// ---- Transition -------------------------------------------------------------------------------

TEST_F(MergingModelTest, EgoStepIsThePapersFrenetModelWithLaneChange) {
  auto model = Make(Deterministic());
  MergingModel::State s;
  for (double d : {-0.5, 0.0, 1.0, 1.6}) {
    for (int action = 0; action < model->NumActions(); ++action) {
      s.p0 = 120.0;
      s.d0 = d;
      s.v0 = 20.0;
      s.lane0 = 0;
      MergingModel::State next;
      model->StepEgo(s, model->action(action), &next);
      const EgoControl control{model->action(action).a, model->action(action).dtheta};
      const EgoState expected = StepEgoFast(road_, EgoState{s.p0, s.d0, s.v0, 0}, control, 1.0);
      EXPECT_EQ(next.lane0, expected.lane);
      EXPECT_NEAR(next.p0, expected.p, 1e-6);
      EXPECT_NEAR(next.d0, expected.d, 1e-6);
      EXPECT_DOUBLE_EQ(next.v0, expected.v);
    }
  }
  // From d = 1.6 with +2 deg at 20 m/s: d_hat = 1.6 + 20 sin(2 deg) = 2.298 > w / 2: lane 1.
  s.d0 = 1.6;
  MergingModel::State next;
  model->StepEgo(s, model->action(ActionIndex(*model, 0.0, 2.0)), &next);
  EXPECT_EQ(next.lane0, 1);
  EXPECT_NEAR(next.d0, 1.6 + 20.0 * std::sin(2.0 * kPi / 180.0) - kLaneWidth, 1e-6);
}

TEST_F(MergingModelTest, OthersFollowIdmBehindTheirLeaderAndBehindTheEgoInTheirLane) {
  // Ego on the target lane at x = 150 (p = 250); vehicle 1 behind it at x = 130, vehicle 2
  // behind vehicle 1 at x = 100; vehicle 3 on the merge lane at x = 140 (ego not in its lane).
  const double y1 = 0.5 * kLaneWidth;
  const Observation obs = Observe(
      road_, EgoState{250.0, 0.0, 20.0, 1},
      {Vehicle(1, 130.0, y1, 25.0), Vehicle(2, 100.0, y1, 25.0), Vehicle(3, 140.0, -y1, 25.0)});
  PomdpAbtParams params = Deterministic();
  params.observation.threshold = 2.0;  // a finite search threshold: Step generates z
  auto model = MakeWith(params, obs);
  ASSERT_EQ(model->num_vehicles(), 3);
  abt::Rng rng(1);
  MergingModel::State s;
  model->SampleInitialState(rng, s);
  EXPECT_EQ(s.lane[0], 1);
  EXPECT_EQ(s.lane[2], 0);
  EXPECT_NEAR(s.p[0], 230.0, 1e-4);
  MergingModel::State next;
  MergingModel::Observation z;
  const int keep = ActionIndex(*model, 0.0, 0.0);
  model->Step(s, keep, rng, next, z);

  IdmParams idm;  // Table 1
  const double gap_ego = 250.0 - 230.0 - 0.5 * (4.6 + 4.5);
  const double a1 = IdmAcceleration(25.0, 20.0, gap_ego, idm);
  const double gap_12 = 30.0 - 4.6;
  const double a2 = IdmAcceleration(25.0, 25.0, gap_12, idm);
  const double a3 = IdmAcceleration(25.0, 0.0, kIdmFreeRoadGap, idm);
  EXPECT_NEAR(next.v[0], StepNonEgo({230.0, 25.0, 1}, a1, 1.0).v, 1e-4);
  EXPECT_NEAR(next.p[0], StepNonEgo({230.0, 25.0, 1}, a1, 1.0).p, 1e-3);
  EXPECT_NEAR(next.v[1], StepNonEgo({200.0, 25.0, 1}, a2, 1.0).v, 1e-4);
  EXPECT_NEAR(next.v[2], StepNonEgo({140.0, 25.0, 0}, a3, 1.0).v, 1e-4);
  EXPECT_LT(a1, a2);  // the ego ahead makes vehicle 1 brake
  // The observation is phi(p'), v' psi(p') of the next state (R = 0).
  EXPECT_NEAR(z.x[0], next.p[0] - 100.0, 1e-3);
  EXPECT_NEAR(z.y[0], y1, 1e-4);
  EXPECT_NEAR(z.vx[0], next.v[0], 1e-4);
  // The (lane, p) order: lane 0 first, then lane 1 by p.
  EXPECT_EQ(next.order[0], 2);
  EXPECT_EQ(next.order[1], 1);
  EXPECT_EQ(next.order[2], 0);
}

TEST(FastIdmTest, AgreesWithIdmAcceleration) {
  abt::Rng rng(5);
  for (double delta : {4.0, 1.0, 3.5}) {
    for (bool clip : {false, true}) {
      IdmParams params;
      params.delta = delta;
      params.clip_desired_gap = clip;
      const FastIdm fast(params);
      for (int k = 0; k < 500; ++k) {
        const double v = 35.0 * rng.Uniform01();
        const double v_lead = 35.0 * rng.Uniform01();
        const double gap = k % 5 == 0 ? kIdmFreeRoadGap : 80.0 * rng.Uniform01() - 2.0;
        const double omega1 = 3.0 * rng.Gaussian(), omega2 = 0.2 * rng.Gaussian();
        const double expected = IdmAcceleration(v, v_lead, gap, params, omega1, omega2);
        EXPECT_NEAR(fast.Acceleration(v, v_lead, gap, omega1, omega2), expected,
                    1e-12 * std::max(1.0, std::abs(expected)));
      }
    }
  }
}

TEST_F(MergingModelTest, IdmNoiseSpreadsTheOthersWithSigma) {
  const Observation obs =
      Observe(road_, EgoState{50.0, 0.0, 20.0, 0}, {Vehicle(1, 100.0, 0.5 * kLaneWidth, 25.0)});
  PomdpAbtParams params;
  params.idm.v_des_from_speed = false;  // Table 1's v_des for every vehicle
  auto model = MakeWith(params, obs);
  abt::Rng rng(7);
  MergingModel::State s;
  model->SampleInitialState(rng, s);
  s.p[0] = 200.0f;
  s.v[0] = 25.0f;
  double sum = 0.0, sum2 = 0.0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    MergingModel::State next;
    MergingModel::Observation z;
    model->Step(s, 0, rng, next, z);
    sum += next.v[0];
    sum2 += next.v[0] * next.v[0];
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  // a = 1 - (25 / (27.8 + omega1))^4 + omega2: spread from omega1 (sd 3) and omega2 (sd 0.2).
  EXPECT_GT(sd, 0.2);
  EXPECT_LT(sd, 1.0);
  EXPECT_NEAR(mean, 25.0 + IdmAcceleration(25.0, 0.0, kIdmFreeRoadGap, IdmParams{}), 0.15);
}

TEST_F(MergingModelTest, DesiredVelocityFromTheMeasuredSpeed) {
  // A free-road vehicle at 22.5 m/s: with its measured speed as v_des the IDM expects no
  // acceleration; with Table 1's 27.8 m/s about +0.57 m/s^2.
  const Observation obs =
      Observe(road_, EgoState{50.0, 0.0, 20.0, 0}, {Vehicle(1, 100.0, 0.5 * kLaneWidth, 22.5)});
  PomdpAbtParams params = Deterministic();
  params.idm.v_des_from_speed = true;
  auto model = MakeWith(params, obs);
  abt::Rng rng(1);
  MergingModel::State s, next;
  MergingModel::Observation z;
  model->SampleInitialState(rng, s);
  model->Step(s, ActionIndex(*model, 0.0, 0.0), rng, next, z);
  EXPECT_NEAR(next.v[0], 22.5, 1e-4);
  params.idm.v_des_from_speed = false;
  auto paper = MakeWith(params, obs);
  paper->Step(s, ActionIndex(*paper, 0.0, 0.0), rng, next, z);
  EXPECT_NEAR(next.v[0], 22.5 + IdmAcceleration(22.5, 0.0, kIdmFreeRoadGap, IdmParams{}), 1e-4);
  EXPECT_GT(next.v[0], 23.0);
}

// ---- Lane probabilities -----------------------------------------------------------------------

TEST_F(MergingModelTest, LaneProbabilitiesUseF1WithTheHalfWidthAndF2) {
  auto model = Make(PomdpAbtParams{});
  MeasuredVehicle v;
  // On lane 1's centre, aligned: f1 = 1 for lane 1; lane 0 is w = 2 half widths away:
  // f1 = exp(-2^4), P(lane 0) = e^-16 / (1 + e^-16), below min_probability: dropped.
  model->LaneProbabilities(Vec2(150.0, 0.5 * kLaneWidth), Vec2(25.0, 0.0), Vec2(1.0, 0.0), &v);
  ASSERT_EQ(v.num_hypotheses, 1);
  EXPECT_EQ(v.hypotheses[0].lane, 1);
  EXPECT_DOUBLE_EQ(v.hypotheses[0].probability, 1.0);
  EXPECT_NEAR(v.hypotheses[0].p, 250.0, 1e-6);
  EXPECT_NEAR(v.hypotheses[0].v, 25.0, 1e-9);
  // On the boundary line: 50 / 50.
  model->LaneProbabilities(Vec2(150.0, 0.0), Vec2(25.0, 0.0), Vec2(1.0, 0.0), &v);
  ASSERT_EQ(v.num_hypotheses, 2);
  EXPECT_NEAR(v.hypotheses[0].probability, 0.5, 1e-9);
  // 0.5 m left of the boundary, heading 5 deg to the left: both features by the formulas.
  const double angle = 5.0 * kPi / 180.0;
  model->LaneProbabilities(Vec2(150.0, 0.5), Vec2(25.0, 0.0),
                           Vec2(std::cos(angle), std::sin(angle)), &v);
  const double hw = 0.5 * kLaneWidth;
  const double l1 =
      std::exp(-std::pow((hw - 0.5) / hw, 4.0)) * std::exp(3.0 * (std::cos(angle) - 1.0));
  const double l0 =
      std::exp(-std::pow((hw + 0.5) / hw, 4.0)) * std::exp(3.0 * (std::cos(angle) - 1.0));
  ASSERT_EQ(v.num_hypotheses, 2);
  EXPECT_EQ(v.hypotheses[0].lane, 1);
  EXPECT_NEAR(v.hypotheses[0].probability, l1 / (l1 + l0), 1e-9);
  // A vehicle driving the other way: f2 = e^-6 on both lanes, the distances decide.
  model->LaneProbabilities(Vec2(150.0, 0.5 * kLaneWidth), Vec2(-25.0, 0.0), Vec2(-1.0, 0.0), &v);
  EXPECT_EQ(v.hypotheses[0].lane, 1);
  EXPECT_DOUBLE_EQ(v.hypotheses[0].v, 0.0);  // speed along the lane, clamped at 0
}

TEST_F(MergingModelTest, ParticlesSampleTheLaneFromTheLaneProbabilities) {
  const Observation obs =
      Observe(road_, EgoState{50.0, 0.0, 20.0, 0}, {Vehicle(1, 150.0, 0.0, 25.0)});
  auto model = MakeWith(PomdpAbtParams{}, obs);
  abt::Rng rng(3);
  int in_target = 0;
  const int n = 4000;
  double p_sum = 0.0;
  for (int k = 0; k < n; ++k) {
    MergingModel::State s;
    model->SampleInitialState(rng, s);
    EXPECT_EQ(s.p0, 50.0);
    EXPECT_EQ(s.lane0, 0);
    if (s.lane[0] == 1) {
      ++in_target;
      p_sum += s.p[0];
    }
  }
  EXPECT_NEAR(static_cast<double>(in_target) / n, 0.5, 0.03);
  EXPECT_NEAR(p_sum / in_target, 250.0, 0.02);  // epsilon + N(0, R_pos)
}

// ---- Reward and heuristic ---------------------------------------------------------------------

TEST_F(MergingModelTest, RewardHasThePapersFiveTerms) {
  const PomdpAbtParams params = Deterministic();
  const Observation obs = Observe(road_, EgoState{100.0, 0.4, 20.0, 0}, {});
  auto model = MakeWith(params, obs);
  MergingModel::State s;
  s.p0 = 100.0;
  s.d0 = 0.4;
  s.v0 = 20.0;
  s.lane0 = 0;
  MergingModel::State next = s;
  const int action = ActionIndex(*model, 0.5, -1.0);
  const double dtheta = yaml::DegreesToRadians(-1.0);
  const double r_vel = -100.0 * (27.8 - 20.0);
  const double r_input = -100.0 * 0.25 - 10.0 * (180.0 / kPi) * (180.0 / kPi) * dtheta * dtheta;
  const double t_left = (300.0 - 100.0) / 20.0;
  const double d_des = 0.4 - kLaneWidth;
  const double r_change =
      -1000.0 - 10000.0 * (1.0 / t_left + 100.0 / 300.0) - 500.0 * d_des * d_des;
  const double r_center = -500.0 * 0.4 * 0.4;
  EXPECT_NEAR(model->DesiredLaneOffset(s), d_des, 1e-9);
  EXPECT_NEAR(model->Reward(s, action, next), r_vel + r_input + r_change + r_center, 1e-6);

  // In the target lane: no r_change; |Dv| < 1: quadratic.
  s.lane0 = 1;
  s.p0 = 300.0;
  s.v0 = 27.3;
  s.d0 = -0.2;
  next = s;
  EXPECT_NEAR(model->Reward(s, action, next), -100.0 * 0.25 + r_input - 500.0 * 0.04, 1e-6);
  // Too fast by 2 m/s: Dv = -2 < 1, quadratic.
  s.v0 = 29.8;
  EXPECT_NEAR(model->Reward(s, action, next), -100.0 * 4.0 + r_input - 500.0 * 0.04, 1e-6);
}

TEST_F(MergingModelTest, EndOfLaneTermIsGuardedAtTheEnd) {
  auto model = MakeWith(Deterministic(), Observe(road_, EgoState{100.0, 0.0, 20.0, 0}, {}));
  MergingModel::State s;
  s.lane0 = 0;
  s.v0 = 20.0;
  s.p0 = 310.0;  // past the end of the merge lane: t_left floored at 0.1 s, and a crash
  MergingModel::State next = s;
  const int keep = ActionIndex(*model, 0.0, 0.0);
  const double expected =
      -100.0 * 7.8 - 1e6 -
      (1000.0 + 10000.0 * (10.0 + 310.0 / 300.0) + 500.0 * kLaneWidth * kLaneWidth);
  EXPECT_TRUE(model->Crashed(s, 0.0));
  EXPECT_NEAR(model->Reward(s, keep, next), expected, 1e-3);
}

TEST_F(MergingModelTest, CrashIsOverlapOrBoundsExceeded) {
  const Observation obs = Observe(road_, EgoState{100.0, 0.0, 20.0, 0},
                                  {Vehicle(1, 103.0, -0.5 * kLaneWidth + 0.5, 20.0)});
  auto model = MakeWith(Deterministic(), obs);
  abt::Rng rng(1);
  MergingModel::State s;
  model->SampleInitialState(rng, s);
  ASSERT_EQ(s.lane[0], 0);
  EXPECT_TRUE(model->Crashed(s, 0.0));  // 3 m ahead, same lane
  s.p[0] = 110.0f;
  EXPECT_FALSE(model->Crashed(s, 0.0));
  // Right bound of the merge lane (no right neighbour): W/2 cos + L/2 sin beyond w/2.
  s.d0 = -(0.5 * kLaneWidth - 1.0) - 0.01;
  EXPECT_TRUE(model->Crashed(s, 0.0));
  s.d0 = -(0.5 * kLaneWidth - 1.0) + 0.01;
  EXPECT_FALSE(model->Crashed(s, 0.0));
  EXPECT_TRUE(model->Crashed(s, yaml::DegreesToRadians(-2.0)));  // the corner reaches out
  // Left side of the merge lane before p = 40 has a neighbour (no change allowed): not a bound.
  s.p0 = 20.0;
  s.d0 = 1.5;
  EXPECT_FALSE(model->Crashed(s, 0.0));
}

TEST_F(MergingModelTest, CrashTestWithinTheStepCatchesAPassingVehicle) {
  // The ego (20 m/s) drifts left into the target lane while a vehicle 5 m behind passes on it at
  // 31 m/s: the boxes are clear at both instants (5 m behind, then about 5.7 m ahead) and
  // overlap in between.
  const Observation obs =
      Observe(road_, EgoState{200.0, 1.45, 20.0, 0}, {Vehicle(1, 195.0, 0.5 * kLaneWidth, 31.0)});
  PomdpAbtParams params = Deterministic();
  auto model = MakeWith(params, obs);
  abt::Rng rng(1);
  MergingModel::State s;
  model->SampleInitialState(rng, s);
  ASSERT_EQ(s.lane[0], 1);
  const int left = ActionIndex(*model, 0.0, 2.0);
  MergingModel::State next;
  MergingModel::Observation z;
  model->Step(s, left, rng, next, z);
  ASSERT_EQ(next.lane0, 1);
  EXPECT_FALSE(model->Crashed(s, model->action(left).dtheta));
  EXPECT_FALSE(model->Crashed(next, model->action(left).dtheta));
  EXPECT_TRUE(model->CrashedDuring(s, left, next));
  params.reward.crash_substeps = 1;  // the paper's instants only
  auto literal = MakeWith(params, obs);
  EXPECT_FALSE(literal->CrashedDuring(s, left, next));
}

TEST_F(MergingModelTest, HeuristicIsTimeToTheDesiredLanePlusCrash) {
  auto model = MakeWith(Deterministic(), Observe(road_, EgoState{100.0, 0.0, 20.0, 0}, {}));
  MergingModel::State s;
  s.p0 = 100.0;
  s.d0 = 0.3;
  s.v0 = 20.0;
  s.lane0 = 0;
  const double expected =
      -100.0 * std::abs((0.3 - kLaneWidth) / (20.0 * std::sin(2.0 * kPi / 180.0)));
  EXPECT_NEAR(model->HeuristicOf(s), expected, 1e-6);
  s.d0 = -1.5;  // out of the right bound
  EXPECT_NEAR(model->HeuristicOf(s),
              -100.0 * std::abs((-1.5 - kLaneWidth) / (20.0 * std::sin(2.0 * kPi / 180.0))) - 1e6,
              1e-6);
}

TEST_F(MergingModelTest, RootParticlesStepFromTheRootsExactEgo) {
  auto model = Make(Deterministic());
  const Observation obs = Observe(road_, EgoState{100.0, 0.0, 20.0, 0}, {});
  const MergeMeasurement m = model->Measure(obs);
  model->SetVehicles(m);
  model->SetMeasurement(m, 5);
  model->SetRoot(EgoState{150.0, 0.2, 22.0, 0}, 0.0, 5);
  abt::Rng rng(1);
  MergingModel::State s;
  model->SampleInitialState(rng, s);
  EXPECT_EQ(s.time, 5);
  EXPECT_EQ(s.p0, 100.0);  // a stale ego ...
  MergingModel::State next;
  MergingModel::Observation z;
  model->Step(s, ActionIndex(*model, 0.0, 0.0), rng, next, z);
  EXPECT_NEAR(next.p0, 172.0, 1e-9);  // ... replaced by the root's: 150 + 22 * 1 s
  EXPECT_EQ(next.time, 6);
  MergingModel::State after;
  model->Step(next, ActionIndex(*model, 0.0, 0.0), rng, after, z);
  EXPECT_NEAR(after.p0, 194.0, 1e-9);  // not a root particle: its own ego
}

// ---- Observation mapping ----------------------------------------------------------------------

TEST_F(MergingModelTest, ObservationDistanceIsTheLargestPositionPlusWeightedVelocityDifference) {
  const Observation obs = Observe(road_, EgoState{100.0, 0.0, 20.0, 0},
                                  {Vehicle(1, 150.0, 1.875, 25.0), Vehicle(2, 80.0, 1.875, 25.0)});
  PomdpAbtParams params;
  params.observation.threshold = 1.0;
  auto model = MakeWith(params, obs);
  MergingModel::Observation a = model->MakeObservation(model->Measure(obs));
  EXPECT_EQ(a.kind, MergingModel::ObservationKind::kMeasured);
  a.kind = MergingModel::ObservationKind::kSearch;
  MergingModel::Observation b = a;
  EXPECT_EQ(model->ObservationDistance(a, b), 0.0);
  b.x[0] += 0.3f;
  b.y[0] += 0.4f;   // 0.5 m
  b.vx[1] += 0.6f;  // 0.6 m/s x 1 s
  EXPECT_NEAR(model->MeasurementDistance(a, b), 0.6, 1e-6);
  EXPECT_NEAR(model->ObservationDistance(a, b), 0.6, 1e-6);
  EXPECT_NEAR(model->ObservationDistance(b, a), 0.6, 1e-6);
  EXPECT_GT(model->ObservationDistance(a, b, 0.1), 0.1);  // early exit still above the bound
  // Default search threshold .inf: every search observation maps to the one edge.
  auto coarse = MakeWith(PomdpAbtParams{}, obs);
  b.x[1] += 30.0f;
  EXPECT_EQ(coarse->ObservationDistance(a, b), 0.0);
}

TEST_F(MergingModelTest, TheRealObservationMatchesOnlyUpdateParticlesWithinTheUpdateThreshold) {
  const Observation obs =
      Observe(road_, EgoState{100.0, 0.0, 20.0, 0}, {Vehicle(1, 150.0, 1.875, 25.0)});
  auto model = MakeWith(PomdpAbtParams{}, obs);  // update_threshold_m = 2
  const MergingModel::Observation real = model->MakeObservation(model->Measure(obs));
  MergingModel::Observation other = real;
  other.kind = MergingModel::ObservationKind::kSearch;
  EXPECT_TRUE(std::isinf(model->ObservationDistance(real, other)));  // never a search edge
  other.kind = MergingModel::ObservationKind::kUpdate;
  other.x[0] += 1.5f;
  EXPECT_EQ(model->ObservationDistance(real, other), 0.0);
  EXPECT_EQ(model->ObservationDistance(other, real), 0.0);
  other.vx[0] += 0.6f;  // 1.5 + 0.6 > 2
  EXPECT_TRUE(std::isinf(model->ObservationDistance(real, other)));
  // With a finite search threshold the real observation maps onto search edges by D (reuse).
  PomdpAbtParams finite;
  finite.observation.threshold = 2.0;
  auto reuse = MakeWith(finite, obs);
  other = real;
  other.kind = MergingModel::ObservationKind::kSearch;
  other.x[0] += 1.5f;
  EXPECT_NEAR(reuse->ObservationDistance(real, other), 1.5, 1e-6);
  // Step tags its observations with the phase.
  abt::Rng rng(2);
  MergingModel::State s, next;
  model->SampleInitialState(rng, s);
  MergingModel::Observation z;
  model->Step(s, 0, rng, next, z);
  EXPECT_EQ(z.kind, MergingModel::ObservationKind::kSearch);
  model->BeginUpdate();
  model->Step(s, 0, rng, next, z);
  model->EndUpdate();
  EXPECT_EQ(z.kind, MergingModel::ObservationKind::kUpdate);
}

TEST_F(MergingModelTest, CollisionMarginEnlargesTheEgosRectangle) {
  const Observation obs =
      Observe(road_, EgoState{100.0, 0.0, 20.0, 0}, {Vehicle(1, 104.85, -0.5 * kLaneWidth, 20.0)});
  PomdpAbtParams params = Deterministic();
  auto exact = MakeWith(params, obs);
  params.reward.collision_margin = 0.3;
  auto margin = MakeWith(params, obs);
  abt::Rng rng(1);
  MergingModel::State s;
  exact->SampleInitialState(rng, s);
  // Bumper gap 104.85 - 100 - (4.5 + 4.6) / 2 = 0.3 m: clear, but not by more than the margin.
  EXPECT_FALSE(exact->Crashed(s, 0.0));
  EXPECT_TRUE(margin->Crashed(s, 0.0));
  s.p[0] = 105.2f;
  EXPECT_FALSE(margin->Crashed(s, 0.0));
  // The road bounds keep the true size.
  s.p[0] = 150.0f;
  s.d0 = -(0.5 * kLaneWidth - 1.0) + 0.01;
  EXPECT_FALSE(margin->Crashed(s, 0.0));
}

TEST_F(MergingModelTest, KeepTargetLaneAllowsOnlyActionsThatStayInIt) {
  PomdpAbtParams params = Deterministic();
  EXPECT_TRUE(params.actions.keep_target_lane);  // the default
  auto model = MakeWith(params, Observe(road_, EgoState{100.0, 0.0, 20.0, 0}, {}));
  MergingModel::State s;
  s.p0 = 300.0;
  s.v0 = 20.0;
  s.lane0 = 1;
  s.d0 = 1.5;  // 20 m/s at +2 deg crosses the left edge within the step
  EXPECT_FALSE(model->IsActionAllowed(s, ActionIndex(*model, 0.0, 2.0)));
  EXPECT_TRUE(model->IsActionAllowed(s, ActionIndex(*model, 0.0, 0.0)));
  EXPECT_TRUE(model->IsActionAllowed(s, ActionIndex(*model, 0.0, -2.0)));
  s.lane0 = 0;  // not yet in the target lane: every action
  s.p0 = 100.0;
  EXPECT_TRUE(model->IsActionAllowed(s, ActionIndex(*model, 0.0, 2.0)));
  params.actions.keep_target_lane = false;
  auto free = MakeWith(params, Observe(road_, EgoState{100.0, 0.0, 20.0, 0}, {}));
  s.lane0 = 1;
  s.p0 = 300.0;
  EXPECT_TRUE(free->IsActionAllowed(s, ActionIndex(*free, 0.0, 2.0)));
}

TEST_F(MergingModelTest, HeadingOffsetsAreScaledBelowTheReferenceSpeedOfTheRoot) {
  PomdpAbtParams params = Deterministic();
  params.actions.dtheta_reference_speed = 12.5;
  // At 5 m/s every offset is scaled by 12.5 / 5 = 2.5, up to the vehicle's 5 deg.
  auto slow = MakeWith(params, Observe(road_, EgoState{100.0, 0.0, 5.0, 0}, {}));
  slow->SetRoot(EgoState{100.0, 0.0, 5.0, 0}, 0.0, 0);
  const double deg = kPi / 180.0;
  const int half = ActionIndex(*Make(params), 0.0, 0.5);  // the index of (0, 0.5 deg)
  EXPECT_NEAR(slow->action(half).dtheta, 1.25 * deg, 1e-12);
  EXPECT_NEAR(slow->action(half + 1).dtheta, 2.5 * deg, 1e-12);   // 1 deg
  EXPECT_NEAR(slow->action(half + 2).dtheta, 5.0 * deg, 1e-12);   // 2 deg, at the limit
  EXPECT_NEAR(slow->action(half - 4).dtheta, -5.0 * deg, 1e-12);  // -2 deg
  EXPECT_EQ(slow->action(half - 1).dtheta, 0.0);
  EXPECT_NEAR(slow->action(half + 1).sin_dtheta, std::sin(2.5 * deg), 1e-12);
  // The ego step moves sideways with the scaled offset.
  MergingModel::State s;
  s.p0 = 100.0;
  s.v0 = 5.0;
  s.lane0 = 0;
  MergingModel::State next;
  slow->StepEgo(s, slow->action(half + 1), &next);
  EXPECT_NEAR(next.d0, 5.0 * std::sin(2.5 * deg), 1e-9);
  // At and above the reference speed, and without one, Table 1's offsets.
  slow->SetRoot(EgoState{100.0, 0.0, 12.5, 0}, 0.0, 0);
  EXPECT_NEAR(slow->action(half + 1).dtheta, 1.0 * deg, 1e-12);
  params.actions.dtheta_reference_speed = 0.0;
  auto paper = MakeWith(params, Observe(road_, EgoState{100.0, 0.0, 5.0, 0}, {}));
  paper->SetRoot(EgoState{100.0, 0.0, 5.0, 0}, 0.0, 0);
  EXPECT_NEAR(paper->action(half + 1).dtheta, 1.0 * deg, 1e-12);
}

// The ego noses in from the merge lane at x = 150 (lane 1's p = 250) at 5 m/s; a driver in the
// target lane 10 m behind it (x = 140) at 7 m/s. Without yielding the model's IDM driver ignores
// the ego (it is not in its lane) and speeds up; with yielding it brakes at its yield
// deceleration (1.5 m/s^2 here: sd 0).
TEST_F(MergingModelTest, YieldingFollowersBrakeForAnEgoThatNosesIn) {
  const auto follower_speed = [&](bool yielding, double ego_d, double probability) {
    PomdpAbtParams params = Deterministic();
    params.actions.dtheta_reference_speed = 0.0;
    params.yielding.enabled = yielding;
    params.yielding.probability = probability;
    params.yielding.decel = {1.5, 0.0, 0.5, 3.0};
    const Observation obs =
        Observe(road_, EgoState{150.0, ego_d, 5.0, 0}, {Vehicle(1, 140.0, 0.5 * kLaneWidth, 7.0)});
    auto model = MakeWith(params, obs);
    abt::Rng rng(3);
    MergingModel::State s;
    model->SampleInitialState(rng, s);
    EXPECT_EQ(s.lane[0], 1);
    EXPECT_EQ(s.yield_decel[0], yielding && probability > 0.0 ? 30 : 0);  // 1.5 / 0.05
    MergingModel::State next;
    MergingModel::Observation z;
    model->Step(s, ActionIndex(*model, 0.0, 0.0), rng, next, z);
    return static_cast<double>(next.v[0]);
  };
  const double ignoring = follower_speed(false, 0.5, 1.0);
  EXPECT_GT(ignoring, 7.5);                                      // IDM towards 27.8 m/s
  EXPECT_NEAR(follower_speed(true, 0.5, 1.0), 5.5, 1e-5);        // 0.5 m towards it: yields
  EXPECT_NEAR(follower_speed(true, 0.0, 1.0), ignoring, 1e-6);   // no signal, far from the end
  EXPECT_NEAR(follower_speed(true, 0.5, 0.0), ignoring, 1e-6);   // a driver who never yields
  EXPECT_NEAR(follower_speed(true, -0.5, 1.0), ignoring, 1e-6);  // noses away from the lane
}

TEST_F(MergingModelTest, BrakeForLeaderMakesTheBrakeActionLegalWhenClosingInFast) {
  // The ego in the target lane at 15 m/s; a standing vehicle 12 m ahead (bumper gap 7.45 m:
  // shedding 15 m/s needs 15 m/s^2 there) or 100 m ahead (1.2 m/s^2).
  for (const bool brake_for_leader : {false, true}) {
    PomdpAbtParams params = Deterministic();
    params.actions.brake_for_leader = brake_for_leader;
    for (const double ahead : {12.0, 100.0}) {
      const EgoState ego{250.0, 0.0, 15.0, 1};
      const Observation obs =
          Observe(road_, ego, {Vehicle(1, 150.0 + ahead, 0.5 * kLaneWidth, 0.0)});
      auto model = MakeWith(params, obs);
      abt::Rng rng(5);
      MergingModel::State s;
      model->SampleInitialState(rng, s);
      const int brake = model->NumActions() - 1;
      EXPECT_EQ(model->action(brake).a, -4.0);
      EXPECT_EQ(model->IsActionAllowed(s, brake), brake_for_leader && ahead == 12.0)
          << brake_for_leader << " " << ahead;
    }
  }
}

TEST_F(MergingModelTest, KeepStoppableAllowsOnlyActionsAfterWhichTheEgoCanStillStop) {
  // The merge lane with its 60 m taper (a stop point), the ego on its centre at 10 m/s. In the
  // model's 1 s steps (p' = p + v dt, then v' = v + a dt) the ego travels 10 m in the action's
  // step, then at -4 m/s^2 from 11 m/s (a = +1) 11 + 7 + 3 = 21 m, from 9 m/s (a = -1)
  // 9 + 5 + 1 = 15 m. 28 m before the limit a = +1 is not legal, a = -1 is (with the continuous
  // v^2 / 2b, 10 + 15.1 m, a = +1 would pass).
  const Road road = testing::OnRamp();
  const double limit = CentreStopLimit(LaneStopStation(road, 0, 2.0), 4.5);
  ASSERT_TRUE(std::isfinite(limit));
  for (const bool keep_stoppable : {true, false}) {
    PomdpAbtParams params = Deterministic();
    params.actions.keep_stoppable = keep_stoppable;
    MergingModel model(road, 1, 1.0, 4.5, 2.0, VehicleLimits{}, params);
    MergingModel::State s;
    s.time = model.root_time() + 1;  // not a root particle: its own ego
    s.lane0 = 0;
    s.v0 = 10.0;
    s.p0 = 100.0;  // far from the end: the paper's 35 actions
    for (int i = 0; i < 35; ++i) EXPECT_TRUE(model.IsActionAllowed(s, i)) << i;
    s.p0 = limit - 28.0;
    EXPECT_EQ(model.IsActionAllowed(s, ActionIndex(model, 1.0, 0.0)), !keep_stoppable);
    EXPECT_TRUE(model.IsActionAllowed(s, ActionIndex(model, -1.0, 0.0)));
    EXPECT_TRUE(model.IsActionAllowed(s, ActionIndex(model, -4.0, 0.0)));
    s.p0 = limit - 1.0;  // too late for any stop: every action stays legal
    EXPECT_TRUE(model.IsActionAllowed(s, ActionIndex(model, 1.0, 0.0)));
    // At 3 m/s, 4.2 m before the limit: a stop at the brake's 2 m/s^2 threshold takes 3 + 1 m
    // (not yet an emergency), but after a step at -1 m/s^2 the stop takes 3 + 2 m. No action of
    // the paper's set keeps a stop possible, so the brake actions are legal.
    s.v0 = 3.0;
    s.p0 = limit - 4.2;
    int legal = 0;
    for (int i = 0; i < 35; ++i) legal += model.IsActionAllowed(s, i) ? 1 : 0;
    EXPECT_EQ(legal, keep_stoppable ? 0 : 35);
    EXPECT_EQ(model.IsActionAllowed(s, ActionIndex(model, -4.0, 0.0)), keep_stoppable);
  }
}

TEST_F(MergingModelTest, BrakeActionsTakeEachHeadingOffsetOrGoStraightAhead) {
  for (const bool steers : {true, false}) {
    PomdpAbtParams params = Deterministic();
    params.actions.brake_steers = steers;
    const auto model = Make(params);
    ASSERT_EQ(model->NumActions(), steers ? 42 : 36);
    for (int i = 35; i < model->NumActions(); ++i) EXPECT_EQ(model->action(i).a, -4.0);
    if (steers) {
      for (const double dtheta_deg : {-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0}) {
        EXPECT_GE(ActionIndex(*model, -4.0, dtheta_deg), 35);
      }
    } else {
      EXPECT_EQ(model->action(35).dtheta, 0.0);
    }
  }
}

// ---- Parameters -------------------------------------------------------------------------------

TEST(PomdpAbtParamsTest, DefaultsAreTable1) {
  const PomdpAbtParams p;
  EXPECT_TRUE(p.IsValid());
  EXPECT_EQ(p.solver.episodes, 10000);
  EXPECT_EQ(p.solver.depth, 10);
  EXPECT_EQ(p.solver.particles, 1000);
  EXPECT_EQ(p.solver.ucb_c, 200000.0);
  EXPECT_EQ(p.solver.discount, 1.0);
  EXPECT_EQ(p.actions.accelerations.size() * p.actions.dthetas.size(), 35u);
  EXPECT_NEAR(p.reward.SteerWeight(), 10.0 * (180.0 / kPi) * (180.0 / kPi), 1e-6);
  EXPECT_EQ(p.sigma.v_des_variance, 9.0);
  EXPECT_EQ(p.sigma.accel_variance, 0.04);
  EXPECT_EQ(p.q.position_variance, 0.0);
  EXPECT_EQ(p.r.position_variance, 0.01);
  EXPECT_EQ(p.idm.tau, 1.5);
}

TEST(PomdpAbtParamsTest, ReadsEveryCoefficientFromYamlWithDegrees) {
  const PomdpAbtParams p = yaml::LoadYamlString<PomdpAbtParams>(
      "solver: {episodes: 500, time_budget_ms: 50, depth: 6, particles: 200, ucb_c: 1000,\n"
      "         discount: 0.95, episode_end: at_depth}\n"
      "observation: {threshold_m: 1.5, velocity_weight_s: 0.5, update_threshold_m: 3}\n"
      "actions: {a_mps2: [-1, 1], dtheta_deg: [-3, 0, 1.5]}\n"
      "reward: {R_crash: 1e5, R_acc: 10, R_steer_per_deg2: 1, R_vel: 10, R_center: 50,\n"
      "         R_cst: 100, R_end: 1000, R_dist: 50, R_h: 10, v_des_mps: 30, crash_substeps: 1}\n"
      "idm: {a_max_mps2: 1.5, tau_s: 1.0}\n"
      "Sigma: {v_des_variance: 4}\n"
      "Q: {position_variance: 0.1}\n"
      "R: {velocity_variance: 0.04}\n");
  EXPECT_EQ(p.solver.episodes, 500);
  EXPECT_EQ(p.solver.episode_end, abt::EpisodeEnd::kAtDepth);
  EXPECT_EQ(p.Solver().observation_threshold, 1.5);
  // .inf maps to the largest finite threshold: +inf (never the same) stays above it.
  EXPECT_GT(std::numeric_limits<double>::infinity(),
            PomdpAbtParams{}.Solver().observation_threshold);
  EXPECT_EQ(p.observation.update_threshold, 3.0);
  EXPECT_EQ(p.Solver().max_depth, 6);
  ASSERT_EQ(p.actions.dthetas.size(), 3u);
  EXPECT_EQ(p.actions.dthetas[0], yaml::DegreesToRadians(-3.0));
  EXPECT_EQ(p.actions.dthetas[2], yaml::DegreesToRadians(1.5));
  EXPECT_EQ(p.reward.R_crash, 1e5);
  EXPECT_EQ(p.reward.crash_substeps, 1);
  EXPECT_EQ(p.idm.a_max, 1.5);
  EXPECT_EQ(p.sigma.v_des_variance, 4.0);
  EXPECT_EQ(p.q.position_variance, 0.1);
  EXPECT_EQ(p.r.velocity_variance, 0.04);
  EXPECT_TRUE(p.IsValid());
  const PomdpAbtParams y = yaml::LoadYamlString<PomdpAbtParams>(
      "actions: {dtheta_reference_speed_mps: 20, brake_for_leader: true, keep_stoppable: false,"
      " brake_steers: false}\n"
      "yielding: {enabled: true, probability: 0.5, yield_decel_mps2: {mean: 1, sd: 0, min: 0.5,"
      " max: 2}, nose_in_heading_deg: 1, zipper_zone_m: 30}\n");
  EXPECT_EQ(y.actions.dtheta_reference_speed, 20.0);
  EXPECT_TRUE(y.actions.brake_for_leader);
  EXPECT_FALSE(y.actions.keep_stoppable);
  EXPECT_FALSE(y.actions.brake_steers);
  EXPECT_TRUE(y.yielding.enabled);
  EXPECT_EQ(y.yielding.probability, 0.5);
  EXPECT_EQ(y.yielding.decel.mean, 1.0);
  EXPECT_EQ(y.yielding.decel.max, 2.0);
  EXPECT_NEAR(y.yielding.conditions.nose_in_heading, kPi / 180.0, 1e-15);
  EXPECT_EQ(y.yielding.conditions.zipper_zone, 30.0);
  EXPECT_TRUE(y.IsValid());
  // Written and read again: equal (degrees written as the text they were read from).
  const std::string text = yaml::SaveYamlString(p);
  EXPECT_NE(text.find("dtheta_deg: [-3, 0, 1.5]"), std::string::npos) << text;
  const PomdpAbtParams again = yaml::LoadYamlString<PomdpAbtParams>(text);
  EXPECT_EQ(again.actions.dthetas, p.actions.dthetas);
  EXPECT_EQ(yaml::SaveYamlString(again), text);
}

TEST(PomdpAbtParamsTest, Table1ConfigSpellsOutTheDefaults) {
  const std::string file = std::string(MERGE_SOURCE_DIR) + "/configs/pomdp_abt_table1.yaml";
  const YAML::Node config = YAML::LoadFile(file);
  const yaml::RawNode params{config["planners"][0]["params"], file, "planners[0].params", 1};
  ASSERT_TRUE(params.present());
  EXPECT_EQ(yaml::SaveYamlString(ReadPlannerParams<PomdpAbtParams>(params)),
            yaml::SaveYamlString(PomdpAbtParams{}));
}

TEST(PomdpAbtParamsTest, RejectsUnknownKeysAndBadValues) {
  EXPECT_THROW(yaml::LoadYamlString<PomdpAbtParams>("reward: {R_crsh: 1}"), yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<PomdpAbtParams>("solver: {discount: 0}"), yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<PomdpAbtParams>("actions: {dtheta_deg: []}"), yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<PomdpAbtParams>("belief: {max_vehicles: 30}"), yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<PomdpAbtParams>("yielding: {probability: 2}"), yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<PomdpAbtParams>("yielding: {yield_decel: 1}"), yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<PomdpAbtParams>("actions: {dtheta_reference_speed_mps: -1}"),
               yaml::YamlError);
  PomdpAbtParams p;
  p.actions.dthetas = {0.0};
  EXPECT_FALSE(p.IsValid());
  p = PomdpAbtParams{};
  p.solver.episodes = 0;  // no episode limit: every planning call's budget ends the search
  EXPECT_TRUE(p.IsValid());
  p.solver.threads = 0;
  std::string error;
  EXPECT_FALSE(p.IsValid(&error));
  EXPECT_NE(error.find("solver.threads"), std::string::npos);
  EXPECT_THROW(yaml::LoadYamlString<PomdpAbtParams>("solver: {threads: 0}"), yaml::YamlError);
}

}  // namespace
}  // namespace merge
