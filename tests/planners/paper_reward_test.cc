// The paper's step reward on the true state (planners/pomdp_abt/paper_reward.h): each term.

#include "planners/pomdp_abt/paper_reward.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "scenarios/scenario.h"
#include "simulation/simulator.h"

namespace merge {
namespace {

TEST(PaperStepReward, EveryTermAsThePaperWritesIt) {
  const auto scenario = LoadedScenario::Load(LoadScenario(
      std::filesystem::path(MERGE_SOURCE_DIR) / "configs" / "scenarios" / "scenario1.yaml"));
  const Road& road = scenario->road();
  const int target = scenario->target_lane();
  PomdpAbtRewardSettings w;  // Table 1
  // In the target lane, on its centre, 2 m/s below v_des: r_vel + r_input only.
  EgoState merged{100.0, 0.0, w.v_des - 2.0, target};
  const EgoControl control{0.5, yaml::DegreesToRadians(1.0)};
  EXPECT_NEAR(PaperStepReward(road, target, merged, control, false, w),
              -w.R_vel * 2.0 - w.R_acc * 0.25 - w.R_steer_per_deg2 * 1.0, 1e-6);
  // Within 1 m/s of v_des r_vel is quadratic; the centreline term; the crash.
  merged.v = w.v_des - 0.5;
  merged.d = 0.4;
  EXPECT_NEAR(PaperStepReward(road, target, merged, {}, true, w),
              -w.R_vel * 0.25 - w.R_center * 0.16 - w.R_crash, 1e-6);
  // In the merge lane: r_change with t_left = (l - p) / v and d_des the offset from the target.
  const EgoState& start = scenario->initial_ego_state();
  ASSERT_NE(start.lane, target);
  const double length = road.lane(start.lane).length();
  const double d_des = road.MapToLane(start.lane, start.p, start.d, target).d;
  const double dv = w.v_des - start.v;
  const double expected = -w.R_vel * dv - w.R_center * start.d * start.d - w.R_cst -
                          w.R_end * (start.v / (length - start.p) + start.p / length) -
                          w.R_dist * d_des * d_des;
  EXPECT_NEAR(PaperStepReward(road, target, start, {}, false, w), expected,
              1e-6 * std::abs(expected));
  // Past the lane's end t_left is floored.
  EgoState past = start;
  past.p = length;
  const double at_end = PaperStepReward(road, target, past, {}, false, w);
  EXPECT_LT(at_end, -w.R_end / w.min_time_left);
}

}  // namespace
}  // namespace merge
