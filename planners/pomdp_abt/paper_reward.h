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

#include "models/road.h"
#include "models/vehicle_models.h"
#include "planners/pomdp_abt/pomdp_abt_params.h"

namespace merge {

double PaperStepReward(const Road& road, int target_lane, const EgoState& ego,
                       const EgoControl& control, bool crashed,
                       const PomdpAbtRewardSettings& weights);

}  // namespace merge
