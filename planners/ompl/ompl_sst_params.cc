// OmplSstParams::IsValid: the constraints of Serialize and the cross-field ones
// (ompl_sst_planner.h).
#include "planners/ompl/ompl_sst_planner.h"

#include <cmath>
#include <string>

namespace merge {
namespace {

bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = "OmplSstParams: " + message;
  return false;
}

}  // namespace

bool OmplSstParams::IsValid(std::string* error) const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  const SpaceTimeMergeParams& m = model;
  if (!positive(m.horizon_s)) return Fail(error, "horizon_s must be > 0");
  if (!positive(m.min_plan_duration) || m.min_plan_duration >= m.horizon_s) {
    return Fail(error, "min_plan_duration_s must be > 0 and < horizon_s");
  }
  if (!positive(m.check_step)) return Fail(error, "check_step_s must be > 0");
  if (!positive(m.integration_step) || m.integration_step > m.check_step) {
    return Fail(error, "integration_step_s must be > 0 and <= check_step_s");
  }
  if (!positive(m.v_des) || !positive(m.v_max))
    return Fail(error, "v_des_mps, v_max_mps must be > 0");
  if (!positive(m.goal_lateral_tolerance))
    return Fail(error, "goal_lateral_tolerance_m must be > 0");
  if (!(m.goal_dtheta_tolerance >= 0.01 * yaml::kRadiansPerDegree &&
        m.goal_dtheta_tolerance <= 45.0 * yaml::kRadiansPerDegree)) {
    return Fail(error, "goal_dtheta_tolerance_deg must be in [0.01, 45]");
  }
  if (!positive(m.headway_ramp)) return Fail(error, "headway_ramp_s must be > 0");
  if (!positive(m.max_dtheta_change)) return Fail(error, "max_dtheta_change_deg must be > 0");
  for (const double v : {m.terminal_check, m.margin_lon, m.margin_lon_growth, m.margin_lat,
                         m.time_headway, m.usable_width_margin, m.lateral_prediction, m.w_lateral,
                         m.w_speed, m.w_accel, m.w_jerk, m.w_dtheta, m.w_dtheta_rate}) {
    if (!non_negative(v)) return Fail(error, "margins, prediction times and weights must be >= 0");
  }
  if (max_iterations < 1) return Fail(error, "max_iterations must be >= 1");
  if (!(budget_fraction > 0.0 && budget_fraction <= 1.0)) {
    return Fail(error, "budget_fraction must be in (0, 1]");
  }
  if (!positive(max_motion_duration)) return Fail(error, "max_motion_duration_s must be > 0");
  if (!positive(selection_radius) || !positive(pruning_radius)) {
    return Fail(error, "selection_radius and pruning_radius must be > 0");
  }
  if (!(zero_control_probability >= 0.0 && zero_control_probability <= 1.0)) {
    return Fail(error, "zero_control_probability must be in [0, 1]");
  }
  if (!(headway_urgency_shrink >= 0.0 && headway_urgency_shrink <= 1.0)) {
    return Fail(error, "headway_urgency_shrink must be in [0, 1]");
  }
  if (!(gap_bias_probability >= 0.0 && gap_bias_probability <= 1.0)) {
    return Fail(error, "gap_bias_probability must be in [0, 1]");
  }
  if (seed_gaps < 0) return Fail(error, "seed_gaps must be >= 0");
  std::string why;
  if (!seed_policy.IsValid(&why)) return Fail(error, "seed_policy: " + why);
  if (!positive(fallback_decel)) return Fail(error, "fallback_decel_mps2 must be > 0");
  if (!positive(k_lateral)) return Fail(error, "k_lateral_per_s must be > 0");
  return true;
}

}  // namespace merge
