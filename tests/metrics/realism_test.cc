// The WOSAC-style realism score (metrics/realism.h).
#include "metrics/realism.h"
#include "tests/common/straight_road.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace merge {
namespace {

// A straight two-lane road of 1 km; lane 0 at y = 0, lane 1 at y = 3.75, p = x.
Road StraightRoad() { return testing::StraightTwoLaneRoad(1000.0); }

AgentSample Car(int id, double x, double y) {
  AgentSample a;
  a.track_id = id;
  a.x = x;
  a.y = y;
  a.length = 4.5;
  a.width = 2.0;
  a.lane = y > 1.875 ? 1 : 0;
  a.p = x;
  return a;
}

// Two cars in lane 0, 30 m apart, the follower at `follower_speed`, the leader at 25 m/s, with a
// gentle speed wave; `gap_shrink` [m/s] closes the gap (into a collision if large).
TrafficFrames TwoCars(double follower_speed, double lateral = 0.0, double gap_shrink = 0.0) {
  TrafficFrames frames;
  const double dt = 0.1;
  for (int k = 0; k < 100; ++k) {
    const double t = k * dt;
    const double wave = 0.5 * std::sin(t);
    frames.push_back({Car(1, 100.0 + (follower_speed + gap_shrink) * t + wave, lateral),
                      Car(2, 130.0 + 25.0 * t, 0.0)});
  }
  return frames;
}

TEST(RealismTest, TheLogAgainstItselfScoresHighestAndADifferentTrafficLower) {
  const Road road = StraightRoad();
  const TrafficFrames log = TwoCars(25.0);
  const RealismScore itself = ScoreRealism({RealismScenario{&road, 0.1, log, {log, log}}});
  EXPECT_EQ(itself.scenarios, 1);
  EXPECT_EQ(itself.rollouts, 2);
  EXPECT_EQ(itself.vehicles, 2);
  EXPECT_GT(itself.meta, 0.6);
  EXPECT_LE(itself.meta, 1.0);
  // No collision and no off-road in the log or the rollouts: those parts are nearly 1.
  EXPECT_GT(itself.feature[kCollision], 0.9);
  EXPECT_GT(itself.feature[kOffRoad], 0.9);
  // The meta score is the weighted sum of its parts.
  double sum = 0.0;
  for (int f = 0; f < kNumRealismFeatures; ++f) sum += RealismWeight(f) * itself.feature[f];
  EXPECT_NEAR(sum, itself.meta, 1e-12);
  EXPECT_NEAR(itself.kinematic + itself.interactive + itself.map, itself.meta, 1e-12);

  // A follower 8 m/s slower than recorded: its speed no longer looks like the record.
  const RealismScore slower =
      ScoreRealism({RealismScenario{&road, 0.1, log, {TwoCars(17.0), TwoCars(17.0)}}});
  EXPECT_LT(slower.feature[kSpeed], itself.feature[kSpeed]);
  EXPECT_LT(slower.meta, itself.meta);
  // A follower that runs into its leader in every rollout: the collision part drops.
  const RealismScore crashing =
      ScoreRealism({RealismScenario{&road, 0.1, log, {TwoCars(25.0, 0.0, 6.0)}}});
  EXPECT_LT(crashing.feature[kCollision], 0.6);
  // A follower driving beside the road: the map part drops.
  const RealismScore off_road =
      ScoreRealism({RealismScenario{&road, 0.1, log, {TwoCars(25.0, -4.0)}}});
  EXPECT_LT(off_road.map, itself.map);
}

TEST(RealismTest, WeightsAreWosacs) {
  double sum = 0.0, kinematic = 0.0;
  for (int f = 0; f < kNumRealismFeatures; ++f) sum += RealismWeight(f);
  for (int f = kSpeed; f <= kAngularAcceleration; ++f) kinematic += RealismWeight(f);
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_NEAR(kinematic, 0.20, 1e-12);
  EXPECT_NEAR(RealismWeight(kCollision), 0.25, 1e-12);
  EXPECT_NEAR(RealismWeight(kOffRoad), 0.25, 1e-12);
  EXPECT_STREQ(RealismFeatureName(kTimeToCollision), "ttc");
}

TEST(RealismTest, NoRolloutsScoresNothing) {
  const Road road = StraightRoad();
  const RealismScore none = ScoreRealism({RealismScenario{&road, 0.1, TwoCars(25.0), {}}});
  EXPECT_EQ(none.scenarios, 0);
  EXPECT_EQ(none.vehicles, 0);
  EXPECT_EQ(none.meta, 0.0);
}

}  // namespace
}  // namespace merge
