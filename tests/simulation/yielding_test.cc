// Followers yielding to a merger (models/yielding.h): the rule on its own, and in the reactive
// traffic model on the hand-made on-ramp of tests/common/on_ramp.h, where a slow follower in the
// target lane lets an ego waiting at the acceleration lane's end in, and drives past it with
// yielding off.
#include "models/yielding.h"

#include <gtest/gtest.h>

#include <cmath>
#include <unordered_map>
#include <vector>

#include "simulation/traffic_model.h"
#include "tests/common/on_ramp.h"

namespace merge {
namespace {

IdmParams Driver() {
  IdmParams idm;
  idm.v_des = 15.0;
  idm.tau = 1.2;
  idm.a_max = 1.4;
  idm.a_min = -2.0;
  idm.d_min = 2.0;
  idm.clip_desired_gap = true;
  return idm;
}

TEST(YieldingTest, AMergerSignalsByNosingInTurningInOrWaitingAtTheEnd) {
  const YieldingSettings settings;
  MergerView merger;
  merger.to_lane_end = 200.0;
  EXPECT_FALSE(MergerSignals(merger, settings));
  MergerView nose = merger;
  nose.toward_offset = 0.4;
  EXPECT_TRUE(MergerSignals(nose, settings));
  MergerView turn = merger;
  turn.toward_heading = 1.0 * M_PI / 180.0;
  EXPECT_TRUE(MergerSignals(turn, settings));
  MergerView waiting = merger;
  waiting.to_lane_end = 20.0;
  EXPECT_TRUE(MergerSignals(waiting, settings));
  MergerView away = merger;
  away.toward_offset = -0.5;  // drifting to the other side
  EXPECT_FALSE(MergerSignals(away, settings));
}

TEST(YieldingTest, FollowersInCongestionYieldAndFastOnesDoNot) {
  const YieldingSettings settings;
  MergerView merger;
  merger.gap = 12.0;
  merger.v = 2.0;
  merger.to_lane_end = 30.0;
  // Stop-and-go: a driver at 5 m/s brakes gently for the merger waiting 12 m ahead.
  const double a = YieldAcceleration(5.0, Driver(), 1.5, merger, settings);
  ASSERT_TRUE(std::isfinite(a));
  EXPECT_LT(a, 0.0);
  EXPECT_GE(a, -1.5);
  // Not signalling, behind the driver, out of range: no yielding.
  MergerView quiet = merger;
  quiet.to_lane_end = 150.0;
  EXPECT_TRUE(std::isinf(YieldAcceleration(5.0, Driver(), 1.5, quiet, settings)));
  MergerView behind = merger;
  behind.gap = -1.0;
  EXPECT_TRUE(std::isinf(YieldAcceleration(5.0, Driver(), 1.5, behind, settings)));
  MergerView far = merger;
  far.gap = 80.0;
  EXPECT_TRUE(std::isinf(YieldAcceleration(5.0, Driver(), 1.5, far, settings)));
  // At 25 m/s, a merger standing 10 m ahead would need an emergency stop: nobody yields.
  MergerView standing = merger;
  standing.gap = 10.0;
  standing.v = 0.0;
  EXPECT_TRUE(std::isinf(YieldAcceleration(25.0, Driver(), 1.5, standing, settings)));
}

// The follower's final position relative to the ego's rear [m] (negative: behind the ego).
double FollowerAheadOfEgoRear(bool yielding) {
  const Road road = testing::OnRamp();
  TrafficSettings settings;
  settings.mode = TrafficMode::kReactive;
  settings.desired_speed_factor = {1.0, 0.0, 1.0, 1.0};
  settings.time_headway = {1.2, 0.0, 1.2, 1.2};
  settings.politeness = {0.3, 0.0, 0.3, 0.3};
  settings.lane_change_duration = {4.5, 0.0, 4.5, 4.5};
  settings.yield_decel = {1.5, 0.0, 1.5, 1.5};
  settings.threshold = 100.0;  // no lane changes: it may only brake or drive on
  settings.yielding = yielding;
  const std::unordered_map<int, double> mean_speeds{{1, 5.0}};
  constexpr double kDt = 0.04;
  TrafficModel model(road, kDt, settings, 7, &mean_speeds);
  // Lane 1 (p = x + 100, centre y = 1.875): a car at 5 m/s 40 m behind the ego's position.
  AgentSample car;
  car.track_id = 1;
  car.x = 215.0;
  car.y = 1.875;
  car.vx = 5.0;
  car.length = 4.5;
  car.width = 1.9;
  car.lane = 1;
  car.p = car.x + 100.0;
  const std::vector<AgentSample> recorded{car};
  // The ego standing on the merge lane 30 m before its end (x = 270, centre y = -1.875).
  EgoSample ego{0.0, 262.0, -1.875, 0.0, 0.0, 0.0, 0.0, 0, 262.0, 0.0, 4.5, 2.0};
  std::vector<AgentSample> agents;
  model.Start(recorded, &ego, &agents);
  for (int k = 0; k < 500; ++k) model.Step(recorded, &ego, &agents);
  for (const AgentSample& a : agents) {
    if (a.track_id == 1) return (a.x + 0.5 * a.length) - (ego.x - 0.5 * ego.length);
  }
  ADD_FAILURE() << "the follower left";
  return 0.0;
}

TEST(YieldingTest, AFollowerLetsAnEgoWaitingAtTheLanesEndIn) {
  // With yielding it stops behind the ego's rear (room for the ego in front of it); without, it
  // drives on past.
  EXPECT_LT(FollowerAheadOfEgoRear(true), -1.0);
  EXPECT_GT(FollowerAheadOfEgoRear(false), 20.0);
}

}  // namespace
}  // namespace merge
