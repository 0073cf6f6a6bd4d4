#include "planners/common/gap_acceptance.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace merge {

bool GapAcceptanceParams::IsValid(std::string* error) const {
  const auto fail = [&](const char* what) {
    if (error != nullptr) *error = std::string("GapAcceptanceParams: ") + what;
    return false;
  };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto unit = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; };
  if (!non_negative(lead_time)) return fail("lead_time_s must be >= 0");
  if (!non_negative(lag_time)) return fail("lag_time_s must be >= 0");
  if (!non_negative(min_gap)) return fail("min_gap_m must be >= 0");
  if (!unit(shrink)) return fail("shrink must be in [0, 1]");
  if (!unit(min_gap_shrink)) return fail("min_gap_shrink must be in [0, 1]");
  if (!non_negative(anticipation)) return fail("anticipation_s must be >= 0");
  if (!positive(lead_brake)) return fail("lead_brake_mps2 must be > 0");
  if (!non_negative(lag_brake)) return fail("lag_brake_mps2 must be >= 0");
  if (!non_negative(lag_brake_urgent)) return fail("lag_brake_urgent_mps2 must be >= 0");
  if (!positive(escape_accel)) return fail("escape_accel_mps2 must be > 0");
  return true;
}

double GapAcceptanceParams::MinGap(double urgency) const {
  return min_gap * (1.0 - min_gap_shrink * std::clamp(urgency, 0.0, 1.0));
}
double GapAcceptanceParams::CriticalLead(double v, double urgency) const {
  return std::max(MinGap(urgency),
                  lead_time * v * (1.0 - shrink * std::clamp(urgency, 0.0, 1.0)));
}
double GapAcceptanceParams::CriticalLag(double v_follower, double urgency) const {
  return std::max(MinGap(urgency),
                  lag_time * v_follower * (1.0 - shrink * std::clamp(urgency, 0.0, 1.0)));
}

namespace {
// The constant deceleration [m/s^2] a vehicle closing in at `closing` [m/s] needs (beyond the
// other's `relief` [m/s^2]: the ego's escape acceleration) to stay `margin` [m] behind; 0 if it
// is not closing in, +infinity if the gap is already below the margin.
double RequiredBraking(double gap, double margin, double closing, double relief) {
  if (closing <= 0.0) return 0.0;
  if (gap <= margin) return std::numeric_limits<double>::infinity();
  return std::max(0.0, closing * closing / (2.0 * (gap - margin)) - relief);
}
}  // namespace

double ForcedMergeUrgency(double p, double from, double limit) {
  return std::clamp((p - from) / std::max(limit - from, 1.0), 0.0, 1.0);
}

GapCheck CheckGap(double ego_p, double v, double length, const LaneVehicle* leader,
                  const LaneVehicle* follower, double t, double urgency,
                  const GapAcceptanceParams& params, double scale) {
  GapCheck check;
  const double u = std::clamp(urgency, 0.0, 1.0);
  const double g_min = params.MinGap(u);
  if (leader != nullptr) {
    check.lead_gap = BumperGap(ego_p, length, leader->PAt(t), leader->length);
    check.lead_critical = std::max(g_min, scale * params.CriticalLead(v, u));
    const double anticipated = check.lead_gap + (leader->v - v) * params.anticipation;
    check.own_brake = RequiredBraking(check.lead_gap, g_min, v - leader->v, 0.0);
    check.lead_ok = check.lead_gap >= g_min && anticipated >= check.lead_critical &&
                    check.own_brake <= params.lead_brake;
  }
  if (follower != nullptr) {
    check.lag_gap = BumperGap(follower->PAt(t), follower->length, ego_p, length);
    check.lag_critical = std::max(g_min, scale * params.CriticalLag(follower->v, u));
    const double anticipated = check.lag_gap + (v - follower->v) * params.anticipation;
    check.follower_brake =
        RequiredBraking(check.lag_gap, g_min, follower->v - v, params.escape_accel);
    const double b_safe = params.lag_brake + (params.lag_brake_urgent - params.lag_brake) * u;
    check.lag_ok = check.lag_gap >= g_min && anticipated >= check.lag_critical &&
                   check.follower_brake <= b_safe;
  }
  return check;
}

}  // namespace merge
