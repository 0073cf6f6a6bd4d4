#include "planners/pomdp_abt/paper_reward.h"

#include <algorithm>
#include <limits>

namespace merge {

double PaperStepReward(const Road& road, int target_lane, const EgoState& ego,
                       const EgoControl& control, bool crashed,
                       const PomdpAbtRewardSettings& w) {
  const double dv = w.v_des - ego.v;
  double reward = dv >= 1.0 ? -w.R_vel * dv : -w.R_vel * dv * dv;
  reward -= w.R_acc * control.a * control.a + w.SteerWeight() * control.dtheta * control.dtheta;
  if (crashed) reward -= w.R_crash;
  if (ego.lane != target_lane) {
    const double length = road.lane(ego.lane).length();
    const double remaining = length - ego.p;
    double time_left = 0.0;
    if (remaining > 0.0) {
      time_left = ego.v > 0.0 ? remaining / ego.v : std::numeric_limits<double>::infinity();
    }
    time_left = std::max(time_left, w.min_time_left);
    const double d_des = road.MapToLane(ego.lane, ego.p, ego.d, target_lane).d;
    reward -= w.R_cst + w.R_end * (1.0 / time_left + ego.p / length) + w.R_dist * d_des * d_des;
  }
  reward -= w.R_center * ego.d * ego.d;
  return reward;
}

}  // namespace merge
