// The simulator's last-resort lane-end check (simulation/lane_end_guard.h) on the hand-made
// on-ramp of tests/common/on_ramp.h (merge lane 0 narrowing over its last 60 m, target lane 1).
#include "simulation/lane_end_guard.h"

#include <gtest/gtest.h>

#include <cmath>

#include "models/collision.h"
#include "tests/common/on_ramp.h"

namespace merge {
namespace {

using testing::kEgoLength;
using testing::kEgoWidth;
using testing::OnRamp;

TEST(LaneEndGuardTest, StopStationIsWhereTheTaperGetsNarrowerThanTheCar) {
  const Road road = OnRamp();
  const double stop = LaneStopStation(road, 0, kEgoWidth);
  const Lane& merge_lane = road.lane(0);
  ASSERT_TRUE(std::isfinite(stop));
  EXPECT_LT(stop, merge_lane.length());
  EXPECT_GT(stop, merge_lane.length() - 60.0);  // inside the taper
  EXPECT_GE(merge_lane.Width(stop - 1.0), kEgoWidth + 0.2 - 0.1);
  EXPECT_LT(merge_lane.Width(stop + 1.0), kEgoWidth + 0.2);
  // The target lane does not end: no stop point.
  EXPECT_TRUE(std::isinf(LaneStopStation(road, 1, kEgoWidth)));
}

TEST(LaneEndGuardTest, LeavesAControlThatCanStillStopAlone) {
  const Road road = OnRamp();
  const double stop = LaneStopStation(road, 0, kEgoWidth);
  const VehicleLimits limits;
  const EgoControl speed_up{2.0, 0.0};
  // 150 m before the stop point at 20 m/s: accelerating for 1 s still leaves room to stop.
  EXPECT_EQ(GuardedAcceleration(road, EgoState{stop - 150.0, 0.0, 20.0, 0}, speed_up, 1.0, stop,
                                kEgoLength, limits),
            2.0);
}

TEST(LaneEndGuardTest, ReplacesAControlThatCannotStopByTheBrakingThatCan) {
  const Road road = OnRamp();
  const double stop = LaneStopStation(road, 0, kEgoWidth);
  const VehicleLimits limits;
  const EgoState state{stop - 60.0, 0.0, 20.0, 0};
  const double a = GuardedAcceleration(road, state, EgoControl{1.0, 0.0}, 1.0, stop, kEgoLength,
                                       limits);
  EXPECT_LT(a, 0.0);
  EXPECT_GE(a, limits.a_min);
  // Braking at a from here stops the front before the stop point.
  const double stopped_at = state.p + state.v * state.v / (-2.0 * a);
  EXPECT_LE(stopped_at + 0.5 * kEgoLength, stop);
  // Already braking harder than needed: kept.
  EXPECT_EQ(GuardedAcceleration(road, state, EgoControl{-4.0, 0.0}, 1.0, stop, kEgoLength,
                                limits),
            -4.0);
}

TEST(LaneEndGuardTest, LeavesALaneChangeThatCrossesBeforeTheStopPoint) {
  const Road road = OnRamp();
  const double stop = LaneStopStation(road, 0, kEgoWidth);
  const VehicleLimits limits;
  // 0.5 m from the lane line, steering left at 5 degrees: across after ~6 m.
  const double half = 0.5 * road.lane(0).Width(stop - 40.0);
  const EgoState state{stop - 40.0, half - 0.5, 20.0, 0};
  const EgoControl steer{1.0, 5.0 * M_PI / 180.0};
  EXPECT_EQ(GuardedAcceleration(road, state, steer, 1.0, stop, kEgoLength, limits), 1.0);
  // Straight ahead from the same state it would be replaced.
  EXPECT_LT(GuardedAcceleration(road, state, EgoControl{1.0, 0.0}, 1.0, stop, kEgoLength, limits),
            0.0);
}

TEST(LaneEndGuardTest, AnEgoThatAlwaysAcceleratesStaysOnTheRoad) {
  // Closed loop at the paper's 1 s period: the controller always asks for +2 m/s^2 straight
  // ahead; with the guard the ego stops inside the merge lane and never leaves the road.
  const Road road = OnRamp();
  const double stop = LaneStopStation(road, 0, kEgoWidth);
  const VehicleLimits limits;
  EgoState ego{60.0, 0.0, 25.0, 0};
  int overrides = 0;
  for (int call = 0; call < 30; ++call) {
    EgoControl control{limits.a_max, 0.0};
    const double guarded = GuardedAcceleration(road, ego, control, 1.0, stop, kEgoLength, limits);
    if (guarded < control.a) ++overrides;
    control.a = guarded;
    for (int k = 0; k < 25; ++k) {
      ego = StepEgo(road, ego, control, 0.04);
      ASSERT_EQ(CheckRoadBounds(road, ego, control.dtheta, kEgoLength, kEgoWidth),
                RoadBound::kInside)
          << "call " << call << " p " << ego.p << " v " << ego.v;
    }
  }
  EXPECT_GT(overrides, 0);
  EXPECT_LT(ego.v, 0.05);
  EXPECT_EQ(ego.lane, 0);
  EXPECT_LE(ego.p + 0.5 * kEgoLength, stop);
}

}  // namespace
}  // namespace merge
