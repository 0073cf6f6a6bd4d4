// The rule planners' shared module (planners/common): the gap enumerator, the gap-acceptance
// rule and the rollout's judgement of collisions.

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "planners/common/gap_acceptance.h"
#include "planners/common/gaps.h"
#include "planners/common/merge_scene.h"
#include "planners/common/rollout.h"
#include "tests/common/on_ramp.h"

namespace merge {
namespace {

using testing::Agent;
using testing::ObserveAt;
using testing::OnRamp;

TEST(EnumerateGapsTest, GivesNPlusOneGapsFromTheRearWhateverTheOrder) {
  const std::vector<Gap> gaps =
      EnumerateGaps(std::vector<GapMember>{{7, 50.0}, {3, 10.0}, {5, 30.0}});
  ASSERT_EQ(gaps.size(), 4u);
  EXPECT_EQ(gaps[0].follower, -1);
  EXPECT_EQ(gaps[0].leader, 3);
  EXPECT_EQ(gaps[1].follower, 3);
  EXPECT_EQ(gaps[1].leader, 5);
  EXPECT_EQ(gaps[2].follower, 5);
  EXPECT_EQ(gaps[2].leader, 7);
  EXPECT_EQ(gaps[3].follower, 7);
  EXPECT_EQ(gaps[3].leader, -1);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(gaps[k].rank, k);
  const std::vector<Gap> empty = EnumerateGaps(std::vector<GapMember>{});
  ASSERT_EQ(empty.size(), 1u);
  EXPECT_EQ(empty[0].follower, -1);
  EXPECT_EQ(empty[0].leader, -1);
}

TEST(GapWindowTest, KeepsTheRequiredGapsAndMovesWithTheVehicles) {
  const std::vector<LaneVehicle> lane = {{1, 100.0, 20.0, 4.0, 1.8}, {2, 150.0, 25.0, 6.0, 2.0}};
  const std::vector<Gap> gaps = EnumerateGaps(lane);
  const GapWindow now = WindowAt(lane, gaps[1], 0.0, 4.5, 10.0, 8.0);
  EXPECT_DOUBLE_EQ(now.lo, 100.0 + 0.5 * (4.0 + 4.5) + 8.0);
  EXPECT_DOUBLE_EQ(now.hi, 150.0 - 0.5 * (6.0 + 4.5) - 10.0);
  const GapWindow later = WindowAt(lane, gaps[1], 2.0, 4.5, 10.0, 8.0);
  EXPECT_DOUBLE_EQ(later.lo, now.lo + 40.0);
  EXPECT_DOUBLE_EQ(later.hi, now.hi + 50.0);
  EXPECT_TRUE(std::isinf(WindowAt(lane, gaps[2], 0.0, 4.5, 10.0, 8.0).hi));
}

TEST(GapAcceptanceTest, CriticalGapsShrinkWithUrgency) {
  const GapAcceptanceParams rule;
  EXPECT_DOUBLE_EQ(rule.CriticalLead(20.0, 0.0), 16.0);  // T_lead v
  EXPECT_DOUBLE_EQ(rule.CriticalLag(20.0, 0.0), 22.0);   // T_lag v_F
  EXPECT_DOUBLE_EQ(rule.CriticalLead(20.0, 1.0), 4.8);   // (1 - s) at the lane's end
  EXPECT_DOUBLE_EQ(rule.CriticalLag(1.0, 1.0), 1.5);     // g_min (1 - s_min)
  // A 15 m lead gap at equal speed: refused at u = 0, accepted at u = 1.
  const LaneVehicle leader{1, 100.0 + 15.0 + 4.5, 20.0, 4.5, 1.8};
  EXPECT_FALSE(CheckGap(100.0, 20.0, 4.5, &leader, nullptr, 0.0, 0.0, rule).Accepted());
  EXPECT_TRUE(CheckGap(100.0, 20.0, 4.5, &leader, nullptr, 0.0, 1.0, rule).Accepted());
}

TEST(GapAcceptanceTest, AFasterFollowerMustNotNeedToBrakeWhileThereIsTime) {
  const GapAcceptanceParams rule;
  // 50 m behind at 32 m/s, the ego at 20 m/s, u = 0.1: long enough by the critical lag gap
  // (50 - 12 >= 1.1 * 32 * 0.93), but the follower needs 12^2 / (2 (50 - g_min')) - 1 = 0.53
  // m/s^2 of braking, more than b_safe(0.1) = 0.2: refused; at the lane's end (b_safe = 2)
  // accepted.
  const LaneVehicle follower{2, 100.0 - 50.0 - 4.5, 32.0, 4.5, 1.8};
  const GapCheck early = CheckGap(100.0, 20.0, 4.5, nullptr, &follower, 0.0, 0.1, rule);
  EXPECT_FALSE(early.lag_ok);
  EXPECT_NEAR(early.follower_brake, 144.0 / (2.0 * (50.0 - rule.MinGap(0.1))) - 1.0, 1e-9);
  EXPECT_TRUE(CheckGap(100.0, 20.0, 4.5, nullptr, &follower, 0.0, 1.0, rule).lag_ok);
}

TEST(RolloutMergeTest, JudgesCollisionsFromBehindAsNotTheEgosFault) {
  const Road road = OnRamp();
  // A stopped car 40 m ahead in the merge lane: keeping the lane, IDM brakes for it and the
  // rollout stays collision-free.
  const std::vector<Agent> agents = {Agent{1, 0, 140.0, 0.0}};
  const Observation obs =
      ObserveAt(road, 0.0, EgoState{100.0, 0.0, 15.0, 0}, EgoControl{}, agents, 0.2);
  const MergePolicyParams params;
  const MergeScene scene(obs, 1, params.Scene());
  const PolicyEgo ego{obs.ego.state, 0.0, 0.0, obs.ego.length, obs.ego.width};
  MergeProposal stay;
  stay.merge = false;
  const RolloutResult braking =
      RolloutMerge(scene, params, stay, MergePolicyState{}, ego, obs.limits, RolloutParams{});
  EXPECT_FALSE(braking.collision);
  EXPECT_TRUE(braking.Feasible());
  EXPECT_LT(braking.end_speed, 1.0);
  // Against a car driving into the ego from behind (constant speed: it does not brake): a
  // collision, but not the ego's fault.
  const std::vector<Agent> behind = {Agent{2, 0, 80.0, 30.0}};
  const Observation obs2 =
      ObserveAt(road, 0.0, EgoState{100.0, 0.0, 5.0, 0}, EgoControl{}, behind, 0.2);
  const MergeScene scene2(obs2, 1, params.Scene());
  const PolicyEgo ego2{obs2.ego.state, 0.0, 0.0, obs2.ego.length, obs2.ego.width};
  const RolloutResult hit =
      RolloutMerge(scene2, params, stay, MergePolicyState{}, ego2, obs2.limits, RolloutParams{});
  EXPECT_TRUE(hit.collision);
  EXPECT_FALSE(hit.collision_at_fault);
  EXPECT_TRUE(hit.Feasible());
}

}  // namespace
}  // namespace merge
