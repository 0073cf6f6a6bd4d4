#pragma once
// Forward simulation of the merge policy (merge_policy.h) against the scene's predicted traffic
// (constant speed along each vehicle's nearest lane, offset kept), as PDM-Closed scores its
// proposals (D. Dauner, M. Hallgarten, A. Geiger, K. Chitta, "Parting with Misconceptions about
// Learning-based Vehicle Motion Planning", CoRL 2023): the policy decides every
// decision_period_s, the ego follows the simulator's Frenet model (StepEgoFast), and every step
// is checked for overlap with the predicted vehicles, for the road's bounds and for the lane's
// end. pdm_rules scores the result; ompl_sst takes its controls as a seed.

#include <limits>
#include <vector>

#include "planners/common/merge_policy.h"
#include "planners/planner.h"

namespace merge {

struct RolloutParams {
  double horizon = 8.0;          ///< [s]
  double step = 0.2;             ///< integration and check step [s]
  double decision_period = 0.2;  ///< the policy decides at multiples of this [s] (>= step)
};

struct RolloutResult {
  std::vector<EgoState> states;      ///< after each step (states[0] the start)
  std::vector<EgoControl> controls;  ///< held over each step
  std::vector<PlannedPoint> trajectory;  ///< global points at each step
  bool collision = false;           ///< any overlap with a predicted vehicle
  double collision_time = std::numeric_limits<double>::infinity();  ///< the first one's [s]
  bool collision_at_fault = false;  ///< an overlap with a vehicle ahead of the ego, or while the
                                    ///< ego was changing lanes
  bool off_road = false;            ///< the ego's rectangle left the road
  bool past_end = false;            ///< still in the source lane beyond its deadline
  /// When the first at-fault collision, road exit or pass of the lane's end happened [s].
  double failure_time = std::numeric_limits<double>::infinity();
  bool Feasible() const { return !collision_at_fault && !off_road && !past_end; }
  bool merged = false;              ///< reached the next lane (or started in the target lane)
  double merge_time = std::numeric_limits<double>::infinity();
  double progress = 0.0;            ///< distance along the next lane's p [m]
  double min_ttc_front = std::numeric_limits<double>::infinity();  ///< to the leader [s]
  double min_ttc_rear = std::numeric_limits<double>::infinity();   ///< from the follower [s]
  double max_abs_accel = 0.0;       ///< [m/s^2]
  double max_abs_jerk = 0.0;        ///< [m/s^3]
  double end_speed = 0.0;           ///< [m/s]
};

/// Simulates `proposal` from `ego` with a copy of `state` (the caller's is not changed).
RolloutResult RolloutMerge(const MergeScene& scene, const MergePolicyParams& params,
                           const MergeProposal& proposal, MergePolicyState state,
                           const PolicyEgo& ego, const VehicleLimits& limits,
                           const RolloutParams& rollout);

}  // namespace merge
