#pragma once
// The paper's reward r^k (Reward Function and Heuristics) on the simulator's true state, with the
// weights of pomdp_abt's `reward` section (issue 21: the Python environment's reward, so a
// learned policy optimises what the POMDP planner optimises). The same terms as the planner's
// model (merging_model.h, "Reward"):
//   r^k = r_vel(v) + r_input(a, Dtheta) + r_crash + r_change - R_center d^2
// with the state's terms on the ego at the start of the control period, the input the control
// held over it, and r_crash = -R_crash if the period ended in a collision or off the road (in
// the model the crash term of a state is in the reward of the step that leaves it; in an
// environment the episode ends at the crash, so the step into it carries it).

#include <algorithm>
#include <limits>

#include "models/road.h"
#include "models/vehicle_models.h"
#include "planners/pomdp_abt/pomdp_abt_params.h"

namespace merge {

/// r_change's magnitude for an ego at p [m] along a lane of length `length` [m] that is not the
/// target lane, at speed v [m/s], with d_des its offset from the target lane's centre [m]:
/// R_cst + R_end (1 / t_left + p / l) + R_dist d_des^2, t_left = (l - p) / v floored at
/// min_time_left. Inline: the model's hot path and PaperStepReward share it.
inline double LaneChangePenalty(const PomdpAbtRewardSettings& w, double p, double v,
                                double length, double d_des) {
  const double remaining = length - p;
  double time_left = 0.0;
  if (remaining > 0.0)
    time_left = v > 0.0 ? remaining / v : std::numeric_limits<double>::infinity();
  time_left = std::max(time_left, w.min_time_left);
  return w.R_cst + w.R_end * (1.0 / time_left + p / length) + w.R_dist * d_des * d_des;
}

/// r^k from its parts: speed v [m/s], input (a [m/s^2], dtheta [rad]) with R_steer per rad^2
/// `steer_weight`, the crash flag, LaneChangePenalty (0 in the target lane) and the centre offset
/// d [m]. The model's reward (MergingModel::RewardOf) and PaperStepReward.
inline double PaperReward(const PomdpAbtRewardSettings& w, double steer_weight, double v,
                          double a, double dtheta, bool crashed, double change_penalty, double d) {
  const double dv = w.v_des - v;
  double reward = dv >= 1.0 ? -w.R_vel * dv : -w.R_vel * dv * dv;  // r_vel
  reward -= w.R_acc * a * a + steer_weight * dtheta * dtheta;       // r_input
  if (crashed) reward -= w.R_crash;                                 // r_crash
  reward -= change_penalty;                                         // r_change
  reward -= w.R_center * d * d;                                     // centreline
  return reward;
}

double PaperStepReward(const Road& road, int target_lane, const EgoState& ego,
                       const EgoControl& control, bool crashed,
                       const PomdpAbtRewardSettings& weights);

}  // namespace merge
