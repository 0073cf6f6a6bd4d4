#include "planners/pomdp_abt/paper_reward.h"

namespace merge {

double PaperStepReward(const Road& road, int target_lane, const EgoState& ego,
                       const EgoControl& control, bool crashed,
                       const PomdpAbtRewardSettings& w) {
  const double change =
      ego.lane == target_lane
          ? 0.0
          : LaneChangePenalty(w, ego.p, ego.v, road.lane(ego.lane).length(),
                              road.MapToLane(ego.lane, ego.p, ego.d, target_lane).d);
  return PaperReward(w, w.SteerWeight(), ego.v, control.a, control.dtheta, crashed, change, ego.d);
}

}  // namespace merge
