// Per-run metrics (metrics/run_metrics.h) on hand-made traces with known answers: constant jerk,
// circles of known radius, boxes closing at known speed, car following at a known gap, a merge at a
// known step, every outcome, comfort bounds, timing percentiles, and the runs.csv columns.

#include "metrics/run_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "metrics/derivatives.h"
#include "metrics/safety.h"
#include "metrics/statistics.h"

namespace merge {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDt = 0.04;  // the recording's 25 Hz

// Straight road along +x: lane i has its centreline at y = -3.5 i and p = x.
double LaneY(int lane) { return -3.5 * lane; }

// A trace of n steps with no vehicles, ego standing at the origin of lane 1 (the start lane);
// lane 0 is the target.
SimulationTrace EmptyTrace(int n) {
  SimulationTrace trace;
  trace.scenario = "hand_made";
  trace.dt = kDt;
  trace.target_lane = 0;
  trace.start_lane = 1;
  trace.start_lane_length = 300.0;
  trace.v_des = 27.8;
  trace.ego.resize(n);
  trace.others.resize(n);
  for (int k = 0; k < n; ++k) {
    EgoSample& s = trace.ego[k];
    s.t = k * kDt;
    s.lane = 1;
    s.y = LaneY(1);
  }
  return trace;
}

// Ego driving along lane `lane` of the straight road at arc length p and speed v.
void SetEgoOnLane(EgoSample* s, int lane, double p, double v) {
  s->lane = lane;
  s->p = p;
  s->x = p;
  s->y = LaneY(lane);
  s->heading = 0.0;
  s->v = v;
}

AgentSample CarOnLane(int id, int lane, double p, double v, double length = 4.5) {
  AgentSample a;
  a.track_id = id;
  a.lane = lane;
  a.p = p;
  a.x = p;
  a.y = LaneY(lane);
  a.vx = v;
  a.length = length;
  a.width = 2.0;
  return a;
}

// Ego moving along a fixed heading with v(t) = v0 + a0 t + j t^2 / 2 (constant jerk j).
SimulationTrace ConstantJerkTrace(int n, double heading, double v0, double a0, double j) {
  SimulationTrace trace = EmptyTrace(n);
  for (int k = 0; k < n; ++k) {
    EgoSample& s = trace.ego[k];
    const double t = s.t;
    const double distance = v0 * t + a0 * t * t / 2.0 + j * t * t * t / 6.0;
    s.x = distance * std::cos(heading);
    s.y = distance * std::sin(heading);
    s.heading = heading;
    s.v = v0 + a0 * t + j * t * t / 2.0;
  }
  return trace;
}

// Ego on a circle of radius r (counter-clockwise) at constant speed v, starting at heading psi0;
// the reported heading is wrapped into (-pi, pi].
SimulationTrace CircleTrace(int n, double v, double r, double psi0 = 0.0) {
  SimulationTrace trace = EmptyTrace(n);
  for (int k = 0; k < n; ++k) {
    EgoSample& s = trace.ego[k];
    const double psi = psi0 + v / r * s.t;
    s.x = r * std::sin(psi);
    s.y = -r * std::cos(psi);
    s.heading = std::atan2(std::sin(psi), std::cos(psi));
    s.v = v;
  }
  return trace;
}

// ----------------------------------------------------------------------------------------------
// Derivative helpers.

TEST(DerivativesTest, SavitzkyGolayIsExactOnQuadraticsIncludingTheEdges) {
  std::vector<double> values;
  for (int k = 0; k < 40; ++k) {
    const double t = k * 0.1;
    values.push_back(3.0 - 2.0 * t + 0.75 * t * t);
  }
  for (int h : {1, 3, 7}) {
    const std::vector<double> derivative = SavitzkyGolayDerivative(values, 0.1, h, 2);
    ASSERT_EQ(derivative.size(), values.size());
    for (int k = 0; k < 40; ++k) {
      EXPECT_NEAR(derivative[k], -2.0 + 1.5 * k * 0.1, 1e-9) << "h=" << h << " k=" << k;
    }
  }
}

TEST(DerivativesTest, HalfWindowOneIsTheCentralDifference) {
  const std::vector<double> values = {0.0, 1.0, 0.0, 4.0, 2.0};
  const std::vector<double> derivative = SavitzkyGolayDerivative(values, 0.5, 1, 2);
  EXPECT_NEAR(derivative[1], (0.0 - 0.0) / 1.0, 1e-12);
  EXPECT_NEAR(derivative[2], (4.0 - 1.0) / 1.0, 1e-12);
  EXPECT_NEAR(derivative[3], (2.0 - 0.0) / 1.0, 1e-12);
  // Edge: derivative at the start of the parabola through the first three samples.
  EXPECT_NEAR(derivative[0], (-3.0 * 0.0 + 4.0 * 1.0 - 0.0) / 1.0, 1e-12);
}

TEST(DerivativesTest, WindowShrinksToShortSignalsAndRejectsTooShortOnes) {
  const std::vector<double> three = {1.0, 2.0, 4.0};
  const std::vector<double> derivative = SavitzkyGolayDerivative(three, 1.0, 10, 2);
  EXPECT_NEAR(derivative[1], 1.5, 1e-12);
  EXPECT_THROW(SavitzkyGolayDerivative({1.0, 2.0}, 1.0, 1, 2), std::invalid_argument);
  EXPECT_THROW(SavitzkyGolayDerivative(three, 0.0, 1, 2), std::invalid_argument);
}

TEST(DerivativesTest, HalfWindowForSpan) {
  EXPECT_EQ(HalfWindowForSpan(0.7, 0.04, 2), 9);   // round(8.75)
  EXPECT_EQ(HalfWindowForSpan(1.4, 0.04, 2), 18);  // round(17.5)
  EXPECT_EQ(HalfWindowForSpan(0.4, 0.1, 2), 2);    // nuPlan's 5-sample window at 10 Hz
  EXPECT_EQ(HalfWindowForSpan(0.0, 0.04, 2), 1);
  EXPECT_EQ(HalfWindowForSpan(0.0, 0.04, 4), 2);
}

TEST(DerivativesTest, UnwrapAnglesRemovesTwoPiJumps) {
  const double pi = std::numbers::pi;
  const std::vector<double> unwrapped = UnwrapAngles({pi - 0.1, -pi + 0.1, -pi + 0.3, pi - 0.1});
  EXPECT_NEAR(unwrapped[0], pi - 0.1, 1e-12);
  EXPECT_NEAR(unwrapped[1], pi + 0.1, 1e-12);
  EXPECT_NEAR(unwrapped[2], pi + 0.3, 1e-12);
  EXPECT_NEAR(unwrapped[3], pi - 0.1, 1e-12);
}

// ----------------------------------------------------------------------------------------------
// Statistics.

TEST(StatisticsTest, PercentileInterpolatesBetweenOrderStatistics) {
  EXPECT_DOUBLE_EQ(Percentile({4.0, 1.0, 3.0, 2.0}, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(Percentile({4.0, 1.0, 3.0, 2.0}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Percentile({4.0, 1.0, 3.0, 2.0}, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(Percentile({7.0}, 0.95), 7.0);
  EXPECT_TRUE(std::isnan(Percentile({}, 0.5)));
  EXPECT_THROW(Percentile({1.0}, 1.5), std::invalid_argument);
  EXPECT_DOUBLE_EQ(Mean({1.0, 2.0, 6.0}), 3.0);
  EXPECT_NEAR(SampleStandardDeviation({2, 4, 4, 4, 5, 5, 7, 9}), std::sqrt(32.0 / 7.0), 1e-12);
  EXPECT_TRUE(std::isnan(SampleStandardDeviation({1.0})));
}

// ----------------------------------------------------------------------------------------------
// Comfort.

class ConstantJerkTest : public ::testing::TestWithParam<double> {};

TEST_P(ConstantJerkTest, JerkAndAccelerationAreExact) {
  MetricsSettings settings;
  settings.accel_window_s = settings.jerk_window_s = settings.yaw_rate_window_s = GetParam();
  const double j = 0.3;
  const double a0 = -1.0;
  const SimulationTrace trace = ConstantJerkTrace(251, 0.6, 20.0, a0, j);  // 10 s
  const EgoKinematics kin = ComputeEgoKinematics(trace, settings);
  ASSERT_EQ(kin.lon_accel_mps2.size(), trace.ego.size());
  for (std::size_t k = 0; k < trace.ego.size(); ++k) {
    const double t = trace.ego[k].t;
    ASSERT_NEAR(kin.lon_accel_mps2[k], a0 + j * t, 1e-8) << "k=" << k;
    ASSERT_NEAR(kin.lat_accel_mps2[k], 0.0, 1e-8) << "k=" << k;
    ASSERT_NEAR(kin.lon_jerk_mps3[k], j, 1e-8) << "k=" << k;
    ASSERT_NEAR(kin.jerk_mps3[k], j, 1e-8) << "k=" << k;
    ASSERT_NEAR(kin.yaw_rate_radps[k], 0.0, 1e-9) << "k=" << k;
  }
  const RunMetrics m = ComputeRunMetrics(trace, settings);
  EXPECT_NEAR(m.max_abs_jerk_mps3, j, 1e-8);
  EXPECT_NEAR(m.rms_jerk_mps3, j, 1e-8);
  EXPECT_NEAR(m.max_abs_lon_jerk_mps3, j, 1e-8);
  EXPECT_NEAR(m.min_lon_accel_mps2, -1.0, 1e-8);
  EXPECT_NEAR(m.max_lon_accel_mps2, 2.0, 1e-8);
  EXPECT_NEAR(m.max_abs_lon_accel_mps2, 2.0, 1e-8);
  EXPECT_NEAR(m.max_abs_lat_accel_mps2, 0.0, 1e-8);
  EXPECT_NEAR(m.max_abs_yaw_rate_radps, 0.0, 1e-9);
  EXPECT_TRUE(m.comfortable);
}

INSTANTIATE_TEST_SUITE_P(Windows, ConstantJerkTest,
                         ::testing::Values(0.7 /* default accel span */, 0.0 /* central */),
                         [](const ::testing::TestParamInfo<double>& info) {
                           return info.param > 0.0 ? std::string("accel_span_0_7s")
                                                   : std::string("central_difference");
                         });

TEST(ComfortTest, CircleGivesLateralAccelerationAndYawRate) {
  const double v = 20.0;
  const double r = 200.0;
  const RunMetrics m = ComputeRunMetrics(CircleTrace(251, v, r));
  EXPECT_NEAR(m.max_abs_lat_accel_mps2, v * v / r, 0.01 * v * v / r);
  EXPECT_NEAR(m.max_abs_yaw_rate_radps, v / r, 1e-9);
  EXPECT_NEAR(m.max_abs_lon_accel_mps2, 0.0, 1e-3);
  // Jerk of uniform circular motion: |d/dt a| = v^3 / r^2.
  EXPECT_NEAR(m.max_abs_jerk_mps3, v * v * v / (r * r), 0.01 * v * v * v / (r * r));
  EXPECT_TRUE(m.comfortable);
}

TEST(ComfortTest, HeadingWrapAtPiDoesNotCreateYawRate) {
  // Driving west, the heading crosses +-pi at t = 5 s; 0.01 rad/s throughout.
  const double omega = 0.01;
  const double r = 25.0 / omega;
  const RunMetrics m = ComputeRunMetrics(CircleTrace(251, 25.0, r, std::numbers::pi - 0.05));
  EXPECT_NEAR(m.max_abs_yaw_rate_radps, omega, 1e-9);
  EXPECT_NEAR(m.max_abs_lat_accel_mps2, 25.0 * omega, 1e-3);
  EXPECT_TRUE(m.comfortable);
}

TEST(ComfortTest, EachBoundFailsOnItsOwn) {
  // Lateral acceleration 8 m/s^2 at a yaw rate of 0.4 rad/s.
  RunMetrics m = ComputeRunMetrics(CircleTrace(126, 20.0, 50.0));
  EXPECT_NEAR(m.max_abs_lat_accel_mps2, 8.0, 0.2);
  EXPECT_LT(m.max_abs_yaw_rate_radps, 0.95);
  EXPECT_FALSE(m.comfortable);

  // Yaw rate 1 rad/s at only 2 m/s^2 lateral.
  m = ComputeRunMetrics(CircleTrace(126, 2.0, 2.0));
  EXPECT_NEAR(m.max_abs_yaw_rate_radps, 1.0, 1e-9);
  EXPECT_LT(m.max_abs_lat_accel_mps2, 4.89);
  EXPECT_FALSE(m.comfortable);

  // Longitudinal jerk 5 m/s^3 (above 4.13, below the 8.37 of the jerk magnitude).
  m = ComputeRunMetrics(ConstantJerkTrace(11, 0.0, 20.0, 0.0, 5.0));
  EXPECT_NEAR(m.max_abs_lon_jerk_mps3, 5.0, 1e-8);
  EXPECT_NEAR(m.max_lon_accel_mps2, 2.0, 1e-8);
  EXPECT_FALSE(m.comfortable);

  // Constant acceleration 3 m/s^2 > 2.4, no jerk.
  m = ComputeRunMetrics(ConstantJerkTrace(50, 0.0, 10.0, 3.0, 0.0));
  EXPECT_NEAR(m.max_lon_accel_mps2, 3.0, 1e-8);
  EXPECT_NEAR(m.max_abs_jerk_mps3, 0.0, 1e-8);
  EXPECT_FALSE(m.comfortable);

  // Braking at -4.0 passes, -4.5 does not.
  m = ComputeRunMetrics(ConstantJerkTrace(50, 0.0, 25.0, -4.0, 0.0));
  EXPECT_NEAR(m.min_lon_accel_mps2, -4.0, 1e-8);
  EXPECT_TRUE(m.comfortable);
  m = ComputeRunMetrics(ConstantJerkTrace(50, 0.0, 25.0, -4.5, 0.0));
  EXPECT_NEAR(m.max_abs_lon_accel_mps2, 4.5, 1e-8);
  EXPECT_FALSE(m.comfortable);

  // The same trace passes with a looser bound.
  MetricsSettings loose;
  loose.min_lon_accel_mps2 = -5.0;
  EXPECT_TRUE(ComputeRunMetrics(ConstantJerkTrace(50, 0.0, 25.0, -4.5, 0.0), loose).comfortable);
}

TEST(ComfortTest, TooShortTraceHasNoComfortValues) {
  SimulationTrace trace = EmptyTrace(2);
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_TRUE(std::isnan(m.max_abs_jerk_mps3));
  EXPECT_TRUE(std::isnan(m.max_abs_lat_accel_mps2));
  EXPECT_FALSE(m.comfortable);
  EXPECT_EQ(m.sim_steps, 1);

  // A planner that fails at its first call leaves the initial sample only.
  SimulationTrace failed = EmptyTrace(1);
  failed.termination = TerminationReason::kPlannerError;
  PlanCall call;
  call.status = PlanCallStatus::kError;
  call.plan_ms = 0.25;
  failed.plan_calls = {call};
  const RunMetrics f = ComputeRunMetrics(failed);
  EXPECT_EQ(f.outcome, RunOutcome::kPlannerError);
  EXPECT_EQ(f.sim_steps, 0);
  EXPECT_EQ(f.duration_s, 0.0);
  EXPECT_EQ(f.plan_ms_max, 0.25);
  EXPECT_TRUE(std::isnan(f.rms_jerk_mps3));
}

// ----------------------------------------------------------------------------------------------
// Time to collision.

OrientedBox Car(double x, double y, double heading = 0.0) {
  return OrientedBox{Vec2(x, y), heading, 4.5, 2.0};
}

TEST(TimeToCollisionTest, RearApproachAtKnownSpeed) {
  // Bumper gap 30 - 4.5 = 25.5 m closing at 10 m/s: contact at 2.55 s, first grid step 2.6 s.
  EXPECT_NEAR(TimeToCollision(Car(0, 0), Vec2(10, 0), Car(30, 0), Vec2(0, 0), 5.0, 0.1), 2.6,
              1e-12);
  // Both moving: closing speed 25 - 15 = 10 m/s, same answer.
  EXPECT_NEAR(TimeToCollision(Car(0, 0), Vec2(25, 0), Car(30, 0), Vec2(15, 0), 5.0, 0.1), 2.6,
              1e-12);
}

TEST(TimeToCollisionTest, LateralApproach) {
  // Side gap 3.55 - 2 = 1.55 m closing at 1 m/s: 1.6 s.
  EXPECT_NEAR(TimeToCollision(Car(0, 0), Vec2(0, 0), Car(1.0, 3.55), Vec2(0, -1), 5.0, 0.1), 1.6,
              1e-12);
}

TEST(TimeToCollisionTest, OverlapNowHorizonAndDiverging) {
  EXPECT_EQ(TimeToCollision(Car(0, 0), Vec2(10, 0), Car(3, 0.5), Vec2(10, 0), 5.0, 0.1), 0.0);
  // Contact at 4.95 s -> 5.0 s (the last step); at 5.05 s -> beyond the horizon.
  EXPECT_NEAR(TimeToCollision(Car(0, 0), Vec2(10, 0), Car(54, 0), Vec2(0, 0), 5.0, 0.1), 5.0,
              1e-12);
  EXPECT_EQ(TimeToCollision(Car(0, 0), Vec2(10, 0), Car(55, 0), Vec2(0, 0), 5.0, 0.1), kInf);
  EXPECT_EQ(TimeToCollision(Car(0, 0), Vec2(10, 0), Car(10, 0), Vec2(12, 0), 5.0, 0.1), kInf);
  // Passing side by side in the next lane never overlaps.
  EXPECT_EQ(TimeToCollision(Car(0, 0), Vec2(20, 0), Car(10, 3.5), Vec2(10, 0), 5.0, 0.1), kInf);
}

TEST(TimeToCollisionTest, RotatedBoxesUseTheirHeadings) {
  // A car crossing at right angles: its 4.5 m length is along y; it needs to close 3 - 1 - 2.25.
  const OrientedBox crossing{Vec2(0.0, 3.0), std::numbers::pi / 2.0, 4.5, 2.0};
  EXPECT_EQ(TimeToCollision(Car(0, 0), Vec2(0, 0), crossing, Vec2(0, 0), 5.0, 0.1), 0.0);
  // Gap 4.5 - 1 - 2.25 = 1.25 m at 1 m/s: contact at 1.25 s, first grid step 1.3 s. (Had its
  // length been across y, the gap would be 4.5 - 1 - 1 = 2.5 m and the answer 2.5 s.)
  const OrientedBox far_crossing{Vec2(0.0, 4.5), std::numbers::pi / 2.0, 4.5, 2.0};
  EXPECT_NEAR(TimeToCollision(Car(0, 0), Vec2(0, 0), far_crossing, Vec2(0, -1), 5.0, 0.1), 1.3,
              1e-12);
}

TEST(RunMetricsSafetyTest, MinTtcIsTheMinimumOverTheRun) {
  // Ego at 10 m/s towards a stopped car, bumper gap 39.95 - 10 t; the run ends at t = 3.4 s with
  // 5.95 m left: projected contact at 0.595 s, first grid step 0.6 s (one step earlier: 0.7 s).
  const int n = 86;  // t = 0 .. 3.4 s
  SimulationTrace trace = EmptyTrace(n);
  for (int k = 0; k < n; ++k) {
    SetEgoOnLane(&trace.ego[k], 1, 10.0 * trace.ego[k].t, 10.0);
    trace.others[k].push_back(CarOnLane(7, 1, 39.95 + 4.5, 0.0));
  }
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_NEAR(m.min_ttc_s, 0.6, 1e-9);
  EXPECT_NEAR(m.min_gap_m, 5.95, 1e-9);
  EXPECT_NEAR(m.min_thw_s, 0.595, 1e-9);
}

// ----------------------------------------------------------------------------------------------
// Gaps and headway.

TEST(RunMetricsSafetyTest, CarFollowingGapAndHeadway) {
  // Ego on lane 2 at 20 m/s; leader (5 m long) 40 m ahead (centres) at 18 m/s:
  // gap(t) = 40 - 2 t - (4.5 + 5) / 2 = 35.25 - 2 t, at t = 5 s 25.25 m, THW 25.25 / 20.
  const int n = 126;  // 5 s
  SimulationTrace trace = EmptyTrace(n);
  for (int k = 0; k < n; ++k) {
    const double t = trace.ego[k].t;
    SetEgoOnLane(&trace.ego[k], 2, 100.0 + 20.0 * t, 20.0);
    const double p = trace.ego[k].p;
    trace.others[k] = {CarOnLane(1, 2, 140.0 + 18.0 * t, 18.0, 5.0),
                       CarOnLane(2, 1, p + 8.0, 20.0),    // closer, but in the next lane
                       CarOnLane(3, 2, p - 10.0, 20.0)};  // behind in the ego's lane
  }
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_NEAR(m.min_gap_m, 25.25, 1e-9);
  EXPECT_NEAR(m.min_thw_s, 25.25 / 20.0, 1e-9);
  EXPECT_EQ(m.min_ttc_s, kInf);  // closing at 2 m/s from 25 m: 12 s, beyond the horizon
  EXPECT_FALSE(m.merged);
  EXPECT_EQ(m.outcome, RunOutcome::kNotMerged);
}

TEST(RunMetricsSafetyTest, NoLeaderGivesInfinity) {
  SimulationTrace trace = EmptyTrace(30);
  for (int k = 0; k < 30; ++k) SetEgoOnLane(&trace.ego[k], 1, 5.0 * trace.ego[k].t, 5.0);
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.min_gap_m, kInf);
  EXPECT_EQ(m.min_thw_s, kInf);
  EXPECT_EQ(m.min_ttc_s, kInf);
}

TEST(NeighborsInLaneTest, PicksTheNearestBumpers) {
  const std::vector<AgentSample> others = {CarOnLane(1, 0, 30.0, 0.0), CarOnLane(2, 0, 60.0, 0.0),
                                           CarOnLane(3, 0, 5.0, 0.0), CarOnLane(4, 0, -20.0, 0.0),
                                           CarOnLane(5, -1, 12.0, 0.0)};
  const LaneNeighbors n = NeighborsInLane(0, 10.0, 4.5, others);
  EXPECT_EQ(n.leader_track_id, 1);
  EXPECT_NEAR(n.leader_gap_m, 20.0 - 4.5, 1e-12);
  EXPECT_EQ(n.follower_track_id, 3);
  EXPECT_NEAR(n.follower_gap_m, 5.0 - 4.5, 1e-12);
  EXPECT_EQ(NeighborsInLane(-1, 10.0, 4.5, others).leader_track_id, -1);
}

// ----------------------------------------------------------------------------------------------
// Merge.

// Ego at 25 m/s on the start lane 1 from p = 20; at step 75 (t = 3 s) it is in the target lane 0
// (whose arc length is 7 m ahead of the start lane's). The target lane has a follower 20 m behind
// and a leader 30 m ahead (centres), both at 25 m/s; after t = 8 s the follower closes at 3 m/s.
SimulationTrace MergeTrace() {
  const int n = 301;  // 12 s
  SimulationTrace trace = EmptyTrace(n);
  for (int k = 0; k < n; ++k) {
    const double t = trace.ego[k].t;
    const double p_start = 20.0 + 25.0 * t;
    const bool merged = k >= 75;
    SetEgoOnLane(&trace.ego[k], merged ? 0 : 1, merged ? p_start + 7.0 : p_start, 25.0);
    trace.ego[k].x = p_start;
    const double p_target = p_start + 7.0;
    const double follower_gap = t <= 8.0 ? 15.5 : 15.5 - 3.0 * (t - 8.0);
    trace.others[k] = {CarOnLane(1, 0, p_target - follower_gap - 4.5, 25.0),
                       CarOnLane(2, 0, p_target + 30.0, 25.0)};
    for (AgentSample& a : trace.others[k]) a.x = a.p - 7.0;  // the global frame is the start lane's
  }
  return trace;
}

TEST(RunMetricsMergeTest, KnownMergeTimePositionAndRemainingLane) {
  const RunMetrics m = ComputeRunMetrics(MergeTrace());
  EXPECT_TRUE(m.merged);
  EXPECT_EQ(m.outcome, RunOutcome::kMerged);
  EXPECT_TRUE(m.success);
  EXPECT_NEAR(m.merge_time_s, 3.0, 1e-9);
  // Last start-lane sample: step 74, t = 2.96 s, p = 20 + 25 * 2.96 = 94.
  EXPECT_NEAR(m.merge_position_m, 94.0, 1e-9);
  EXPECT_NEAR(m.remaining_lane_m, 300.0 - 94.0, 1e-9);
  EXPECT_NEAR(m.duration_s, 12.0, 1e-9);
  EXPECT_EQ(m.sim_steps, 300);
  EXPECT_NEAR(m.mean_speed_mps, 25.0, 1e-12);
  EXPECT_NEAR(m.speed_rms_error_mps, 2.8, 1e-9);
}

TEST(RunMetricsMergeTest, PostMergeGapsWithinTheWindow) {
  const SimulationTrace trace = MergeTrace();
  RunMetrics m = ComputeRunMetrics(trace);  // window 5 s: t in [3, 8]
  EXPECT_NEAR(m.post_merge_min_gap_follower_m, 15.5, 1e-9);
  EXPECT_NEAR(m.post_merge_min_gap_leader_m, 30.0 - 4.5, 1e-9);

  MetricsSettings to_the_end;
  to_the_end.post_merge_window_s = kInf;
  m = ComputeRunMetrics(trace, to_the_end);
  EXPECT_NEAR(m.post_merge_min_gap_follower_m, 15.5 - 3.0 * 4.0, 1e-9);
}

TEST(RunMetricsMergeTest, NeighboursAtTheMergeAndMeanAccelerationBefore) {
  SimulationTrace trace = MergeTrace();
  // Constant speed: no mean acceleration; the leader (2) started ahead, so it did not pass.
  RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_NEAR(m.mean_accel_before_merge_mps2, 0.0, 1e-12);
  EXPECT_EQ(m.merge_leader_track_id, 2);
  EXPECT_EQ(m.merge_follower_track_id, 1);
  EXPECT_FALSE(m.merged_behind_passing_vehicle);

  // The ego slows from 25 to 22 m/s before the merge at 3 s (-1 m/s^2 on average) while vehicle 3
  // at 35 m/s, 20 m behind it at the start, passes and is the leader at the merge.
  for (int k = 0; k < static_cast<int>(trace.ego.size()); ++k) {
    EgoSample& s = trace.ego[k];
    s.v = 25.0 - std::min(s.t, 3.0);
    const double p_target = trace.ego[k].x + 7.0;
    AgentSample passer = CarOnLane(3, 0, p_target - 20.0 + 10.0 * s.t, 35.0);
    passer.x = passer.p - 7.0;
    trace.others[k].push_back(passer);
  }
  m = ComputeRunMetrics(trace);
  EXPECT_NEAR(m.mean_accel_before_merge_mps2, -1.0, 1e-9);
  EXPECT_EQ(m.merge_leader_track_id, 3);  // 10 m ahead of the ego's centre at 3 s
  EXPECT_EQ(m.merge_follower_track_id, 1);
  EXPECT_TRUE(m.merged_behind_passing_vehicle);

  // Never merged: nothing defined.
  for (EgoSample& s : trace.ego) s.lane = 1;
  m = ComputeRunMetrics(trace);
  EXPECT_TRUE(std::isnan(m.mean_accel_before_merge_mps2));
  EXPECT_EQ(m.merge_leader_track_id, -1);
  EXPECT_FALSE(m.merged_behind_passing_vehicle);
}

TEST(RunMetricsMergeTest, MergingPastTheLaneEndIsNotSuccess) {
  SimulationTrace trace = MergeTrace();
  trace.start_lane_length = 90.0;
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.outcome, RunOutcome::kMerged);
  EXPECT_NEAR(m.remaining_lane_m, -4.0, 1e-9);
  EXPECT_FALSE(m.success);
}

TEST(RunMetricsMergeTest, NeverMerged) {
  SimulationTrace trace = MergeTrace();
  for (EgoSample& s : trace.ego) s.lane = 1;
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.outcome, RunOutcome::kNotMerged);
  EXPECT_FALSE(m.success);
  EXPECT_TRUE(std::isnan(m.merge_time_s));
  EXPECT_TRUE(std::isnan(m.merge_position_m));
  EXPECT_TRUE(std::isnan(m.remaining_lane_m));
  EXPECT_TRUE(std::isnan(m.post_merge_min_gap_follower_m));
  EXPECT_TRUE(std::isnan(m.post_merge_min_gap_leader_m));
}

// ----------------------------------------------------------------------------------------------
// Outcomes.

TEST(RunMetricsOutcomeTest, CollisionAfterMergeIsACollision) {
  SimulationTrace trace = MergeTrace();
  trace.ego.resize(150);
  trace.others.resize(150);
  trace.termination = TerminationReason::kCollision;
  trace.collisions.push_back({5.96, 2, true, "ego_front"});
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.outcome, RunOutcome::kCollision);
  EXPECT_TRUE(m.collision);
  EXPECT_TRUE(m.at_fault_collision);
  EXPECT_TRUE(m.merged);
  EXPECT_FALSE(m.success);
  EXPECT_NEAR(m.collision_t_s, 5.96, 1e-12);
  EXPECT_EQ(m.collision_kind, "ego_front");
}

TEST(RunMetricsOutcomeTest, NotAtFaultCollision) {
  SimulationTrace trace = MergeTrace();
  trace.termination = TerminationReason::kCollision;
  trace.collisions.push_back({4.0, 1, false, "rear_end_by_other"});
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.outcome, RunOutcome::kCollision);
  EXPECT_FALSE(m.at_fault_collision);
  EXPECT_EQ(m.collision_kind, "rear_end_by_other");
  // A model-driven follower (other_replayed false) could have reacted: not excused.
  EXPECT_FALSE(m.excused_collision);
  EXPECT_TRUE(m.ego_failure);
}

// nuPlan's rule for log replay: what the non-reacting log did to the ego is reported, not counted
// as the ego's failure; an at-fault contact, or one with a model-driven vehicle, is.
TEST(RunMetricsOutcomeTest, CollisionsOfTheNonReactingLogAreExcused) {
  const auto run = [](std::vector<CollisionEvent> events) {
    SimulationTrace trace = MergeTrace();
    trace.termination = TerminationReason::kCollision;
    trace.collisions = std::move(events);
    return ComputeRunMetrics(trace);
  };
  const RunMetrics rear_end = run({{4.0, 1, false, "rear_end_by_other", true, 12.0}});
  EXPECT_EQ(rear_end.outcome, RunOutcome::kCollision);
  EXPECT_FALSE(rear_end.success);
  EXPECT_TRUE(rear_end.excused_collision);
  EXPECT_FALSE(rear_end.ego_failure);

  const RunMetrics stopped = run({{4.0, 1, false, "stopped_ego", true, 0.0}});
  EXPECT_TRUE(stopped.excused_collision);
  EXPECT_FALSE(stopped.ego_failure);

  const RunMetrics lateral = run({{4.0, 1, false, "lateral_by_other", true, 12.0}});
  EXPECT_FALSE(lateral.excused_collision);
  EXPECT_TRUE(lateral.ego_failure);

  const RunMetrics front = run({{4.0, 1, true, "ego_front", true, 12.0}});
  EXPECT_FALSE(front.excused_collision);
  EXPECT_TRUE(front.ego_failure);

  // The first contact was excused but a later one was the ego's fault.
  const RunMetrics later_fault = run(
      {{4.0, 1, false, "rear_end_by_other", true, 12.0}, {4.2, 2, true, "ego_front", true, 12.0}});
  EXPECT_FALSE(later_fault.excused_collision);
  EXPECT_TRUE(later_fault.ego_failure);

  // A success is never an ego failure; a run without a collision that did not merge is.
  EXPECT_FALSE(ComputeRunMetrics(MergeTrace()).ego_failure);
}

TEST(RunMetricsOutcomeTest, OffRoad) {
  SimulationTrace trace = MergeTrace();
  trace.termination = TerminationReason::kOffRoad;
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.outcome, RunOutcome::kOffRoad);
  EXPECT_TRUE(m.off_road);
  EXPECT_FALSE(m.success);
  EXPECT_FALSE(m.collision);
}

TEST(RunMetricsOutcomeTest, PlannerErrorOutranksEverything) {
  SimulationTrace trace = MergeTrace();
  trace.termination = TerminationReason::kPlannerError;
  trace.error_message = "threw std::runtime_error";
  RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.outcome, RunOutcome::kPlannerError);
  EXPECT_FALSE(m.success);

  // A failed call outranks a collision even when the run went on.
  trace = MergeTrace();
  trace.collisions.push_back({4.0, 1, true, "lateral"});
  trace.termination = TerminationReason::kCollision;
  PlanCall failed;
  failed.status = PlanCallStatus::kError;
  trace.plan_calls = {PlanCall{}, failed};
  m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.outcome, RunOutcome::kPlannerError);
  EXPECT_TRUE(m.planner_error);
  EXPECT_TRUE(m.collision);
  EXPECT_EQ(m.plan_errors, 1);
}

TEST(RunMetricsOutcomeTest, CollisionOutranksOffRoad) {
  SimulationTrace trace = MergeTrace();
  trace.termination = TerminationReason::kOffRoad;
  trace.collisions.push_back({4.0, 1, true, "lateral"});
  EXPECT_EQ(ComputeRunMetrics(trace).outcome, RunOutcome::kCollision);
}

TEST(RunMetricsOutcomeTest, OutcomeNamesRoundTrip) {
  for (RunOutcome outcome : {RunOutcome::kMerged, RunOutcome::kCollision, RunOutcome::kOffRoad,
                             RunOutcome::kNotMerged, RunOutcome::kPlannerError}) {
    EXPECT_EQ(ParseRunOutcome(ToString(outcome)), outcome);
  }
  EXPECT_STREQ(ToString(RunOutcome::kOffRoad), "off_road");
  EXPECT_FALSE(ParseRunOutcome("crashed").has_value());
}

// ----------------------------------------------------------------------------------------------
// Timing.

TEST(RunMetricsTimingTest, PercentilesAndCounts) {
  SimulationTrace trace = MergeTrace();
  const std::vector<double> plan_ms = {7, 1, 10, 3, 5, 2, 9, 4, 8, 6};
  for (std::size_t i = 0; i < plan_ms.size(); ++i) {
    PlanCall call;
    call.t = static_cast<double>(i);
    call.plan_ms = plan_ms[i];
    call.budget_ms = 8.5;
    call.deadline_miss = plan_ms[i] > 8.5;
    call.clamped = i % 3 == 0;
    call.safety_override = i >= 8;
    if (i == 2) call.status = PlanCallStatus::kTimeout;
    trace.plan_calls.push_back(call);
  }
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.steps, 10);
  EXPECT_DOUBLE_EQ(m.plan_ms_mean, 5.5);
  EXPECT_DOUBLE_EQ(m.plan_ms_p50, 5.5);
  EXPECT_NEAR(m.plan_ms_p95, 9.55, 1e-12);
  EXPECT_DOUBLE_EQ(m.plan_ms_max, 10.0);
  EXPECT_EQ(m.deadline_misses, 2);
  EXPECT_EQ(m.clamped_controls, 4);
  EXPECT_EQ(m.safety_overrides, 2);
  EXPECT_EQ(m.plan_timeouts, 1);
  EXPECT_EQ(m.plan_errors, 0);
  EXPECT_EQ(m.outcome, RunOutcome::kMerged);  // a timeout is not a planner error
}

TEST(RunMetricsTimingTest, NoPlanningCalls) {
  const RunMetrics m = ComputeRunMetrics(MergeTrace());
  EXPECT_EQ(m.steps, 0);
  EXPECT_TRUE(std::isnan(m.plan_ms_mean));
  EXPECT_TRUE(std::isnan(m.plan_ms_p95));
}

// ----------------------------------------------------------------------------------------------
// Validation.

TEST(RunMetricsValidationTest, MalformedTracesAreRejected) {
  SimulationTrace trace = EmptyTrace(0);
  EXPECT_THROW(ComputeRunMetrics(trace), std::invalid_argument);

  trace = EmptyTrace(10);
  trace.others.resize(9);
  EXPECT_THROW(ComputeRunMetrics(trace), std::invalid_argument);

  trace = EmptyTrace(10);
  trace.ego[5].t += 0.01;
  try {
    ComputeRunMetrics(trace);
    ADD_FAILURE() << "non-uniform samples accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ego sample 5"), std::string::npos) << e.what();
  }

  trace = EmptyTrace(10);
  trace.target_lane = -1;
  EXPECT_THROW(ComputeRunMetrics(trace), std::invalid_argument);

  trace = EmptyTrace(10);
  trace.termination = TerminationReason::kCollision;
  EXPECT_THROW(ComputeRunMetrics(trace), std::invalid_argument);

  trace = EmptyTrace(10);
  trace.ego[3].v = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(ComputeRunMetrics(trace), std::invalid_argument);
}

TEST(RunMetricsValidationTest, SettingsNameTheViolatedField) {
  MetricsSettings settings;
  std::string error;
  EXPECT_TRUE(settings.IsValid(&error)) << error;
  settings.ttc_step_s = 0.0;
  EXPECT_FALSE(settings.IsValid(&error));
  EXPECT_NE(error.find("ttc_step_s"), std::string::npos) << error;
  EXPECT_THROW(ComputeRunMetrics(EmptyTrace(10), settings), std::invalid_argument);

  settings = MetricsSettings{};
  settings.max_lon_accel_mps2 = -5.0;
  EXPECT_FALSE(settings.IsValid(&error));
  EXPECT_NE(error.find("min_lon_accel_mps2"), std::string::npos) << error;
}

TEST(RunMetricsValidationTest, DefaultsAreNuPlansBounds) {
  const MetricsSettings s;
  EXPECT_EQ(s.min_lon_accel_mps2, -4.05);
  EXPECT_EQ(s.max_lon_accel_mps2, 2.40);
  EXPECT_EQ(s.max_abs_lat_accel_mps2, 4.89);
  EXPECT_EQ(s.max_abs_jerk_mps3, 8.37);
  EXPECT_EQ(s.max_abs_lon_jerk_mps3, 4.13);
  EXPECT_EQ(s.max_abs_yaw_rate_radps, 0.95);
  EXPECT_EQ(s.ttc_horizon_s, 5.0);
  EXPECT_EQ(s.ttc_step_s, 0.1);
}

// ----------------------------------------------------------------------------------------------
// runs.csv columns.

std::map<std::string, std::string> AsRow(
    const std::vector<std::pair<std::string, std::string>>& c) {
  return std::map<std::string, std::string>(c.begin(), c.end());
}

TEST(MetricsColumnsTest, FixedOrderUniqueNamesAndTimingSubset) {
  const std::vector<std::string>& names = MetricsColumnNames();
  ASSERT_GE(names.size(), 30u);
  EXPECT_EQ(names.front(), "outcome");
  EXPECT_EQ(names[1], "success");
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size());
  const auto columns = MetricsColumns(ComputeRunMetrics(MergeTrace()));
  ASSERT_EQ(columns.size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) EXPECT_EQ(columns[i].first, names[i]);
  for (const char* required :
       {"collision", "at_fault_collision", "merge_time_s", "merge_position_m", "remaining_lane_m",
        "min_ttc_s", "min_thw_s", "min_gap_m", "post_merge_min_gap_follower_m",
        "post_merge_min_gap_leader_m", "max_abs_lon_accel_mps2", "max_abs_lat_accel_mps2",
        "max_abs_jerk_mps3", "max_abs_lon_jerk_mps3", "rms_jerk_mps3", "max_abs_yaw_rate_radps",
        "comfortable", "mean_speed_mps", "speed_rms_error_mps", "plan_ms_mean", "plan_ms_p50",
        "plan_ms_p95", "plan_ms_max", "deadline_misses", "plan_errors", "clamped_controls",
        "safety_overrides", "steps", "sim_steps"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), required), names.end()) << required;
  }
  for (const std::string& timing : MetricsTimingColumns()) {
    EXPECT_NE(std::find(names.begin(), names.end(), timing), names.end()) << timing;
  }
  EXPECT_TRUE(IsTimingColumn("plan_ms_p95"));
  EXPECT_TRUE(IsTimingColumn("deadline_misses"));
  EXPECT_FALSE(IsTimingColumn("success"));
  EXPECT_FALSE(IsTimingColumn("steps"));
}

TEST(MetricsColumnsTest, NumberFormat) {
  EXPECT_EQ(FormatMetricNumber(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(FormatMetricNumber(kInf), "inf");
  EXPECT_EQ(FormatMetricNumber(-kInf), "-inf");
  EXPECT_EQ(FormatMetricNumber(0.1), "0.1");
  EXPECT_EQ(FormatMetricNumber(2.0), "2");
  const double third = 1.0 / 3.0;
  EXPECT_EQ(ParseMetricNumber(FormatMetricNumber(third)), third);
  EXPECT_EQ(ParseMetricNumber("inf"), kInf);
  EXPECT_TRUE(std::isnan(*ParseMetricNumber("nan")));
  EXPECT_FALSE(ParseMetricNumber("1.5x").has_value());
  EXPECT_FALSE(ParseMetricNumber("").has_value());
}

TEST(MetricsColumnsTest, ColumnsReadBackToTheSameMetrics) {
  SimulationTrace trace = MergeTrace();
  trace.termination = TerminationReason::kCollision;
  trace.collisions.push_back({4.0, 1, true, "lateral"});
  PlanCall call;
  call.plan_ms = 1.0 / 7.0;
  trace.plan_calls = {call, call};
  const RunMetrics m = ComputeRunMetrics(trace);
  const auto columns = MetricsColumns(m);
  const auto row = AsRow(columns);
  EXPECT_EQ(row.at("outcome"), "collision");
  EXPECT_EQ(row.at("success"), "0");
  EXPECT_EQ(row.at("at_fault_collision"), "1");
  EXPECT_EQ(row.at("merge_time_s"), FormatMetricNumber(m.merge_time_s));
  const RunMetrics back = MetricsFromColumns(row);
  EXPECT_EQ(MetricsColumns(back), columns);
  EXPECT_EQ(back.plan_ms_mean, m.plan_ms_mean);
  EXPECT_EQ(back.outcome, RunOutcome::kCollision);
  EXPECT_EQ(back.collision_kind, "lateral");

  // NaN columns of an unmerged run survive the round trip too.
  SimulationTrace unmerged = MergeTrace();
  for (EgoSample& s : unmerged.ego) s.lane = 1;
  const auto unmerged_columns = MetricsColumns(ComputeRunMetrics(unmerged));
  EXPECT_EQ(AsRow(unmerged_columns).at("merge_time_s"), "nan");
  EXPECT_EQ(AsRow(unmerged_columns).at("min_gap_m"), "inf");  // no vehicle in the start lane
  EXPECT_EQ(MetricsColumns(MetricsFromColumns(AsRow(unmerged_columns))), unmerged_columns);
}

TEST(MetricsColumnsTest, ReadingNamesTheBadColumn) {
  auto row = AsRow(MetricsColumns(ComputeRunMetrics(MergeTrace())));
  row["planner"] = "idm_mobil";  // other runs.csv columns are ignored
  EXPECT_NO_THROW(MetricsFromColumns(row));
  row["min_gap_m"] = "wide";
  try {
    MetricsFromColumns(row);
    ADD_FAILURE() << "bad number accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("min_gap_m"), std::string::npos) << e.what();
  }
  row.erase("min_gap_m");
  EXPECT_THROW(MetricsFromColumns(row), std::invalid_argument);
}

}  // namespace
}  // namespace merge
