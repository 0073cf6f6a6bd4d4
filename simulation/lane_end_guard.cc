#include "simulation/lane_end_guard.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace merge {

bool LaneEndsAtMapEdge(const Road& road, int lane) {
  // A taper ends at (nearly) zero width; a lane cut by the map's edge at its full width.
  constexpr double kFullWidth = 2.5;  // [m]
  const Lane& l = road.lane(lane);
  return road.attributes(lane).ends && l.Width(l.length()) >= kFullWidth;
}

double LaneStopStation(const Road& road, int lane, double vehicle_width,
                       const LaneEndGuardParams& params) {
  if (!road.attributes(lane).ends || LaneEndsAtMapEdge(road, lane)) {
    return std::numeric_limits<double>::infinity();
  }
  const Lane& l = road.lane(lane);
  const double narrow = vehicle_width + params.width_margin_m;
  // Walk back from the end while the lane is too narrow: the stop point is where the last
  // stretch of too narrow lane begins (a lane narrow somewhere upstream, e.g. where it opens,
  // does not count).
  constexpr double kStep = 0.5;  // [m]
  double p = l.length();
  while (p > 0.0 && l.Width(std::max(0.0, p - kStep)) < narrow) p -= kStep;
  return std::max(0.0, p);
}

namespace {

// Whether the ego, holding the heading dtheta and acceleration a, has its centre cross into a
// neighbour lane it may change to before its centre reaches p_limit.
bool LeavesLaneBefore(const Road& road, const EgoState& state, const EgoControl& control,
                      double p_limit) {
  const double lateral_rate = state.v * std::sin(control.dtheta);
  if (std::abs(lateral_rate) < 1e-6) return false;
  const Side side = lateral_rate > 0.0 ? Side::kLeft : Side::kRight;
  const double half_width = 0.5 * road.lane(state.lane).Width(state.p);
  const double to_go = half_width - (side == Side::kLeft ? state.d : -state.d);
  if (to_go <= 0.0) return road.ChangeTargetAt(state.lane, side, state.p).has_value();
  // At the held heading the centre moves sin(dtheta) sideways per metre travelled; braking
  // (a < 0) may stop it first.
  const double travel_needed = to_go / std::abs(std::sin(control.dtheta));
  if (control.a < 0.0 && state.v * state.v / (-2.0 * control.a) < travel_needed) return false;
  const double p_cross = state.p + travel_needed * std::cos(control.dtheta);
  return p_cross <= p_limit && road.ChangeTargetAt(state.lane, side, p_cross).has_value();
}

}  // namespace

double GuardedAcceleration(const Road& road, const EgoState& state, const EgoControl& control,
                           double hold_s, double stop_station, double vehicle_length,
                           const VehicleLimits& limits, const LaneEndGuardParams& params) {
  if (!std::isfinite(stop_station)) return control.a;
  const double b = -limits.a_min;  // the hardest braking the ego has [m/s^2]
  const double p_limit = CentreStopLimit(stop_station, vehicle_length, params);
  if (LeavesLaneBefore(road, state, control, p_limit)) return control.a;
  // Holding the control for hold_s (the speed stays >= 0), then braking at b.
  const double v = state.v;
  const double a = control.a;
  const double t_hold = a < 0.0 ? std::min(hold_s, v / -a) : hold_s;
  const double v_hold = std::max(0.0, v + a * t_hold);
  const double p_hold = state.p + v * t_hold + 0.5 * a * t_hold * t_hold;
  if (p_hold + v_hold * v_hold / (2.0 * b) <= p_limit) return control.a;
  const double room = p_limit - state.p;
  if (room <= 0.0 || v <= 0.0) return std::min(control.a, room <= 0.0 ? limits.a_min : 0.0);
  return std::min(control.a, std::max(limits.a_min, -v * v / (2.0 * room)));
}

}  // namespace merge
