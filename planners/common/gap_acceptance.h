#pragma once
// A forced-merging gap-acceptance rule (issue 16) for the rule planners: critical lead and lag
// gaps that shrink as the acceleration lane runs out, as in the merging literature's forced-merge
// models (Y. Kita, "A merging-giveway interaction model of cars in a merging section: a game
// theoretic analysis", Transp. Res. A 33 (1999) 305-312; P. Hidas, "Modelling vehicle
// interactions in microscopic simulation of merging and weaving", Transp. Res. C 13 (2005)
// 37-62; F. Marczak, W. Daamen, C. Buisson, "Merging behaviour: empirical comparison between two
// sites and new theory development", Transp. Res. C 36 (2013) 530-546), plus a safety criterion
// for the new follower in MOBIL's spirit (a bound on the deceleration the change imposes on it).
//
// With urgency u in [0, 1] (0 where the change becomes allowed, 1 at the last point from which
// the change still fits before the lane's end), ego speed v, the leader's and follower's speeds
// v_L, v_F and bumper gaps g_lead, g_lag (all in the target lane at the same time):
//   lead:  g_lead + (v_L - v) t_a >= max(g_min', T_lead v (1 - s u)), and the constant braking
//          the ego needs to stay g_min' behind the leader, (v - v_L)^2 / (2 (g_lead - g_min')),
//          is at most lead_brake;
//   lag:   g_lag + (v - v_F) t_a >= max(g_min', T_lag v_F (1 - s u)), and the braking the
//          follower needs to stay g_min' behind the ego while the ego accelerates at a_esc,
//          (v_F - v)^2 / (2 (g_lag - g_min')) - a_esc, is at most
//          b_safe(u) = lag_brake + (lag_brake_urgent - lag_brake) u;
// with g_min' = g_min (1 - s_min u) and t_a the anticipation time. lag_brake = 0 asks nothing of
// the follower while there is time (replayed traffic does not yield); at the lane's end a merger
// forces its way as humans do. Kinematic bounds, not IDM's: IDM's "intelligent braking" term
// v dv / (2 sqrt(a b)) asks a follower 6.5 m/s faster 50 m behind to brake at 7 m/s^2, and so
// rejects gaps that every human in the data accepted.
//
// Calibration (scripts/calibrate_gap_acceptance.py on the suite's dev split, 176 human merges,
// time gaps at the lane-change start: front gap / ego speed, rear gap / follower speed): the
// smallest gaps any human accepted are 0.85 s in front and 1.17 s behind; the 5th percentiles
// are 1.10-1.31 s in front and 1.21-1.69 s behind for urgency below 0.9 (1.84 s and 1.65 s
// above), the 5th-percentile bumper gaps 7.9-13.4 m in front and 7.2-10.2 m behind. T_lead =
// 0.8 s and T_lag = 1.1 s sit just below the smallest accepted gaps: with no urgency the rule
// accepts what the most assertive human accepted, nothing smaller. g_min = 3 m is the standstill
// gap a congested queue leaves. The data do not show gaps shrinking with urgency (the urgent
// mergers met wide gaps), so s = 0.7 and s_min = 0.5 follow the forced-merge models (and the
// suite's human model, scenarios/synthetic/suite_traffic.h) rather than these data: at the
// lane's end a gap of 0.24 s in front and 0.33 s behind is accepted.

#include <limits>
#include <string>

#include "planners/common/lane_traffic.h"
#include "utilities/yaml_fields.h"

namespace merge {

struct GapAcceptanceParams {
  double lead_time = 0.8;   ///< T_lead [s], key lead_time_s
  double lag_time = 1.1;    ///< T_lag [s], key lag_time_s
  double min_gap = 3.0;     ///< g_min [m], key min_gap_m
  double shrink = 0.7;      ///< s: the critical time gaps' reduction at u = 1 [-], key shrink
  double min_gap_shrink = 0.5;  ///< s_min: g_min's reduction at u = 1 [-], key min_gap_shrink
  double anticipation = 1.0;    ///< t_a [s], key anticipation_s
  double lead_brake = 3.0;      ///< [m/s^2], key lead_brake_mps2
  double lag_brake = 0.0;       ///< follower's braking asked at u = 0 [m/s^2], key lag_brake_mps2
  double lag_brake_urgent = 2.0;  ///< ... at u = 1 [m/s^2], key lag_brake_urgent_mps2
  double escape_accel = 1.0;      ///< a_esc [m/s^2], key escape_accel_mps2

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("lead_time_s", &lead_time, yaml::NonNegative());
    a->Visit("lag_time_s", &lag_time, yaml::NonNegative());
    a->Visit("min_gap_m", &min_gap, yaml::NonNegative());
    a->Visit("shrink", &shrink, yaml::InRange{0.0, 1.0});
    a->Visit("min_gap_shrink", &min_gap_shrink, yaml::InRange{0.0, 1.0});
    a->Visit("anticipation_s", &anticipation, yaml::NonNegative());
    a->Visit("lead_brake_mps2", &lead_brake, yaml::Positive());
    a->Visit("lag_brake_mps2", &lag_brake, yaml::NonNegative());
    a->Visit("lag_brake_urgent_mps2", &lag_brake_urgent, yaml::NonNegative());
    a->Visit("escape_accel_mps2", &escape_accel, yaml::Positive());
  }
  bool IsValid(std::string* error = nullptr) const;

  /// The critical bumper gaps at urgency u for an ego at v and a follower at v_follower [m].
  double CriticalLead(double v, double urgency) const;
  double CriticalLag(double v_follower, double urgency) const;
  double MinGap(double urgency) const;
};

/// The forced-merge urgency at p: 0 where the change becomes allowed (`from`), 1 at `limit`
/// (where it must have started or be done), linear between and clamped to [0, 1]; a stretch
/// shorter than 1 m counts as 1 m. MPC's gap windows and OMPL's headway boxes use it; p, from and
/// limit in one lane's coordinates [m]. (The merge policy measures the same urgency backwards
/// from its limit, merge_policy.cc MergeFrame; equal up to rounding.)
double ForcedMergeUrgency(double p, double from, double limit);

/// What the rule found for one gap.
struct GapCheck {
  bool lead_ok = true, lag_ok = true;
  double lead_gap = std::numeric_limits<double>::infinity();  ///< bumper gap to the leader [m]
  double lag_gap = std::numeric_limits<double>::infinity();   ///< from the follower [m]
  double lead_critical = 0.0, lag_critical = 0.0;             ///< [m]
  double follower_brake = 0.0;  ///< braking the follower needs behind the ego [m/s^2], >= 0
  double own_brake = 0.0;       ///< braking the ego needs behind the leader [m/s^2], >= 0
  bool Accepted() const { return lead_ok && lag_ok; }
};

/// The rule for an ego with centre ego_p (target-lane coordinates), speed v and length `length`
/// between `leader` and `follower` (either may be null) at time t of their constant-speed
/// prediction. `scale` multiplies the critical time gaps (a more or less assertive driver; 1 for
/// the calibrated rule).
GapCheck CheckGap(double ego_p, double v, double length, const LaneVehicle* leader,
                  const LaneVehicle* follower, double t, double urgency,
                  const GapAcceptanceParams& params, double scale = 1.0);

}  // namespace merge
