#pragma once
// The rule-based mandatory-merge policy (issue 16) that idm_mobil executes and pdm_rules varies
// and simulates forward. At every decision, with the ego on a lane it must leave:
//  1. Gap choice. Every gap of the next lane (planners/common/gaps.h) is asked when the ego could
//     first be inside its window -- the calibrated critical lead / lag gaps
//     (gap_acceptance.h) around the gap's vehicles, predicted at constant speed, at the urgency
//     where the ego would meet the gap (a gap too small now may do further down the lane) --
//     within gap_horizon_s, accelerating at most IDM's a_max and braking at most align_brake,
//     before the point from which the change still fits before the deadline. The earliest gap wins
//     (ahead, alongside or behind); the previous call's gap is kept while it is at most
//     gap_hysteresis_s later than the best. A proposal may fix the gap instead.
//  2. Alignment. Outside the window (at the current urgency, or at u = 1 if the gap is smaller
//     than that) the ego approaches a point inside it, critically damped, matching the speed of
//     the vehicle bounding the window (an empty window: a point of it at the alignment time,
//     reached with a constant acceleration); inside it matches the gap's speed (its leader's,
//     else IDM's free road); plus the proposal's speed offset. IDM behind the own
//     lane's leader bounds it from above, and so does a virtual stopped obstacle at the deadline
//     (minus the lateral reserve before a change has started: the distance the change needs at
//     the heading limits from a stop, lateral / tan(dtheta_max)): once stopping there needs
//     end_brake, the ego brakes with what stopping needs. So it keeps
//     the target lane's speed as long as it can still stop, and stops before the lane's end
//     only when no gap can be reached.
//  3. Acceptance. Where a change is allowed and still fits, the gap the ego is in (with a fixed
//     gap: only that one) is checked by the gap-acceptance rule at the current urgency
//       u = 1 - (deadline - reserve - p) / (deadline - reserve - change_from),
//     reserve = lateral / tan(dtheta_max) + v dtheta_max / (2 r) at the ego's speed v (r the
//     heading-rate limit);
//     accepted, the change starts and is kept until the lane switch unless a bumper gap falls
//     below keep_min_gap_m or -- while the ego's rectangle does not yet reach into the next lane
//     -- the braking the follower / the ego would need exceeds keep_brake_mps2 (abort: back to
//     the own lane's centre).
//  4. Lateral: LateralHeadingCommand towards the next lane's centre while changing, else the own
//     lane's centre. Longitudinal: the minimum of the terms above, rate-limited by max_jerk_mps3
//     except when braking harder than IDM's comfortable deceleration is demanded.
// In the next (or target) lane the ego follows its leader with IDM, its headway relaxing from the
// accepted gap's to tau_s over relax_time_s after the change (and during the change IDM behind
// the new leader uses the accepted gap's headway). The policy is deterministic.

#include <limits>
#include <map>
#include <string>

#include "models/idm.h"
#include "planners/common/gap_acceptance.h"
#include "planners/common/merge_scene.h"
#include "utilities/yaml_fields.h"

namespace merge {

/// Limits of the lateral controller.
struct LateralControlLimits {
  double k_lateral = 1.0;          ///< [1/s]
  double dtheta_max = 0.0873;      ///< [rad]
  double dtheta_rate_max = 0.0524; ///< [rad/s]
};

/// Bounded lateral controller of the ego's Frenet point model (d' = v sin(dtheta)). `error` is
/// d - d_target [m] (left positive), `v` the speed over the coming hold [m/s], `dtheta_held` the
/// heading offset being held now [rad], `period` the hold time until the next call [s]. The
/// command aims at the lateral speed -k_lateral * error, bounded so that
///   (a) |dtheta| <= dtheta_max,
///   (b) the heading offset can still be ramped back to 0 at dtheta_rate_max without passing the
///       target (discrete ramp-down distance v (theta^2 / (2 r) + theta T / 2) <= |error|),
///   (c) |dtheta| grows by at most dtheta_rate_max * period beyond |dtheta_held| (shrinking
///       towards 0 is not limited, so an aborted change stops drifting at once), and
///   (d) held for `period`, it does not carry d past the target: v sin(dtheta) period <= |error|
///       (applied last: not overshooting matters more than the heading rate).
/// Returns the heading offset to the lane [rad].
double LateralHeadingCommand(double error, double v, double dtheta_held, double period,
                             const LateralControlLimits& limits);

/// Typed parameters of the merge policy. YAML keys carry their units; angles in degrees.
struct MergePolicyParams {
  // ---- IDM for the ego (Treiber et al. 2000): a comfortable automated car -- gentler than a
  // human (a_max 1.5), comfortable deceleration 2, the paper's 1.5 s headway, 2 m standstill.
  double v_des = 27.8, a_max = 1.5, a_min = -2.0, tau = 1.5, delta = 4.0, d_min = 2.0;
  bool clip_desired_gap = true;  ///< see IdmParams::clip_desired_gap

  GapAcceptanceParams acceptance;  ///< key acceptance

  // ---- Gap choice and alignment.
  double gap_horizon = 15.0;     ///< gaps reachable within this [s], key gap_horizon_s
  double gap_hysteresis = 2.0;   ///< keep the previous gap while this much later [s]
  double align_brake = 2.5;      ///< strongest braking to align [m/s^2], key align_brake_mps2
  double end_brake = 3.0;        ///< braking from which the lane's end is braked for [m/s^2]
  double k_speed = 0.8;          ///< speed matching inside a window [1/s], key k_speed_per_s
  double v_max = 36.0;           ///< the fastest the ego aligns at [m/s], key v_max_mps

  // ---- A started change.
  double keep_min_gap = 1.5;     ///< abort below this bumper gap [m], key keep_min_gap_m
  double keep_brake = 4.0;       ///< abort when the follower / ego would brake harder [m/s^2]
  /// After a change the IDM headway starts at the accepted gap's (at least 0.3 s) and relaxes
  /// back to tau_s over this time (lane-change relaxation, W. J. Schakel, V. L. Knoop, B. van
  /// Arem, "Integrated lane change model with relaxation and synchronization", TRR 2316 (2012)
  /// 47-57): braking to restore the full headway at once would invite the follower's rear-end.
  double relax_time = 8.0;       ///< [s], key relax_time_s

  // ---- Lateral controller and comfort.
  double k_lateral = 1.0;  ///< [1/s], key k_lateral_per_s
  double dtheta_max = 5.0 * yaml::kRadiansPerDegree;       ///< key dtheta_max_deg
  double dtheta_rate_max = 3.0 * yaml::kRadiansPerDegree;  ///< key dtheta_rate_max_deg_per_s
  double max_jerk = 4.0;                                   ///< [m/s^3], key max_jerk_mps3

  // ---- Perception and the lane's end.
  double lane_overlap = 0.3;         ///< [m], key lane_overlap_m
  /// A vehicle moving sideways into a lane counts as in it this long before it arrives [s], key
  /// lateral_anticipation_s (cut-ins: a merger ahead, a weaving driver).
  double lateral_anticipation = 1.0;
  double usable_width_margin = 0.3;  ///< [m], key usable_width_margin_m
  bool end_of_lane_obstacle = true;  ///< brake for a virtual stopped obstacle at the deadline

  IdmParams Idm() const;
  MergeSceneParams Scene() const {
    return MergeSceneParams{lane_overlap, lateral_anticipation, usable_width_margin};
  }

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("v_des_mps", &v_des, yaml::Positive());
    a->Visit("a_max_mps2", &a_max, yaml::Positive());
    a->Visit("a_min_mps2", &a_min,
             yaml::Satisfies{[](double v) { return v < 0.0; }, "a number < 0"});
    a->Visit("tau_s", &tau, yaml::NonNegative());
    a->Visit("delta", &delta, yaml::Positive());
    a->Visit("d_min_m", &d_min, yaml::NonNegative());
    a->Visit("clip_desired_gap", &clip_desired_gap);
    a->Visit("acceptance", &acceptance);
    a->Visit("gap_horizon_s", &gap_horizon, yaml::Positive());
    a->Visit("gap_hysteresis_s", &gap_hysteresis, yaml::NonNegative());
    a->Visit("align_brake_mps2", &align_brake, yaml::Positive());
    a->Visit("end_brake_mps2", &end_brake, yaml::Positive());
    a->Visit("k_speed_per_s", &k_speed, yaml::Positive());
    a->Visit("v_max_mps", &v_max, yaml::Positive());
    a->Visit("keep_min_gap_m", &keep_min_gap, yaml::NonNegative());
    a->Visit("keep_brake_mps2", &keep_brake, yaml::Positive());
    a->Visit("relax_time_s", &relax_time, yaml::NonNegative());
    a->Visit("k_lateral_per_s", &k_lateral, yaml::Positive());
    a->VisitDegrees("dtheta_max_deg", &dtheta_max, yaml::InRange{0.1, 45.0});
    a->VisitDegrees("dtheta_rate_max_deg_per_s", &dtheta_rate_max, yaml::Positive());
    a->Visit("max_jerk_mps3", &max_jerk, yaml::Positive());
    a->Visit("lane_overlap_m", &lane_overlap, yaml::NonNegative());
    a->Visit("lateral_anticipation_s", &lateral_anticipation, yaml::NonNegative());
    a->Visit("usable_width_margin_m", &usable_width_margin, yaml::NonNegative());
    a->Visit("end_of_lane_obstacle", &end_of_lane_obstacle);
  }
  bool IsValid(std::string* error = nullptr) const;
};

/// What a proposal varies (pdm_rules); the default is the policy itself (idm_mobil).
struct MergeProposal {
  bool merge = true;            ///< false: keep the lane, abort a change, stop before the end
  const Gap* gap = nullptr;     ///< fixed target gap of the scene (nullptr: the policy chooses)
  double speed_offset = 0.0;    ///< added to the gap's speed when aligning [m/s]
  double acceptance_scale = 1.0;  ///< scales the critical time gaps (later / earlier change)
};

/// What the policy remembers between decisions.
struct MergePolicyState {
  int from_lane = -1, to_lane = -1;  ///< change in progress, or to_lane < 0
  int gap_follower_id = -2,
      gap_leader_id = -2;  ///< track ids of the chosen gap (-1: open, -2: none)
  int aborts = 0;
  /// Headway relaxation after a change into a short gap: the IDM headway starts at relax_tau and
  /// returns to tau over relax_time_s; relax_left is the time still to go [s].
  double relax_tau = 0.0, relax_left = 0.0;
  bool Changing() const { return to_lane >= 0; }
};

/// The ego as the policy needs it at one decision.
struct PolicyEgo {
  EgoState state;
  double a = 0.0;       ///< acceleration held [m/s^2]
  double dtheta = 0.0;  ///< heading offset held [rad]
  double length = 4.5, width = 2.0;
};

/// One decision at time t of the scene's prediction (0 at the planning call), for a hold of
/// `period` [s] within `limits`. Updates *state; adds diagnostics to *stats when non-null.
EgoControl DecideMerge(const MergeScene& scene, const MergePolicyParams& params,
                       const MergeProposal& proposal, const PolicyEgo& ego, double t,
                       double period, const VehicleLimits& limits, MergePolicyState* state,
                       std::map<std::string, double>* stats = nullptr);

/// The keys DecideMerge adds to *stats, for the StatKeys() of the planners that report them.
inline const std::vector<std::string>& MergePolicyStatKeys() {
  static const std::vector<std::string> keys = {"a_align_mps2",
                                                "a_idm_mps2",
                                                "aborts",
                                                "changing_lane",
                                                "end_gap_m",
                                                "gap_accepted",
                                                "gap_rank",
                                                "gap_time_s",
                                                "lateral_error_m",
                                                "leader_gap_m",
                                                "leader_speed_mps",
                                                "relax_tau_s",
                                                "target_follower_gap_m",
                                                "target_leader_gap_m",
                                                "urgency"};
  return keys;
}

/// The gaps of the scene that the policy could align with from `ego` at time t of the scene's
/// prediction, with their earliest alignment time after t [s] (finite only), earliest first.
struct ReachableGap {
  const Gap* gap = nullptr;
  double time = std::numeric_limits<double>::infinity();
};
std::vector<ReachableGap> ReachableGaps(const MergeScene& scene, const MergePolicyParams& params,
                                        const PolicyEgo& ego, const VehicleLimits& limits,
                                        double t = 0.0);

}  // namespace merge
