#pragma once
// The simulator's last-resort safety check (issue 22), the same for every planner: a control
// that, held for the control period, leaves the ego unable to stop before the end of a lane it
// is not leaving is replaced by the braking that can. Running off the taper of an acceleration
// lane is the worst outcome a merge planner can have; the check does not make a planner good,
// it makes the table show which planner needed it and how often (PlanCall::safety_override,
// runs.csv column safety_overrides).
//
// The lane's stop point is where it gets narrower than the ego plus a margin (a taper), or its
// end; the ego's front must stop before it. Lanes that do not end, and lanes that end at the
// edge of the map at full width (LaneEndsAtMapEdge), have none. The ego "is leaving" the lane
// when, with the held heading, its centre crosses into a neighbour lane it may change to
// before it reaches the stop point; then nothing is replaced (a merge under way goes on).

#include "models/road.h"
#include "models/vehicle_models.h"
#include "simulation/observation.h"

namespace merge {

/// Whether `lane` ends at the edge of the map at full width (at least 2.5 m wide at its end, as a
/// main lane cut by the recorded area is), rather than in a taper. Driving past such an end ends a
/// run as TerminationReason::kLeftMap, not as off-road.
bool LaneEndsAtMapEdge(const Road& road, int lane);

struct LaneEndGuardParams {
  double width_margin_m = 0.2;  ///< the lane is "too narrow" below the ego's width + this [m]
  double stop_margin_m = 1.0;   ///< the front stops this far before the stop point [m]
};

/// Arc length on `lane` where the ego's front must stop: the first point from which on the lane
/// stays narrower than vehicle_width + width_margin_m up to its end, else the lane's end;
/// +infinity for a lane that does not end or ends at the map's edge.
double LaneStopStation(const Road& road, int lane, double vehicle_width,
                       const LaneEndGuardParams& params = {});

/// Where the ego's centre must stop on a lane with stop point `stop_station`: its front
/// stop_margin_m before it (+infinity stays +infinity). The guard and planners that plan to
/// stop (pomdp_abt) use the same limit.
inline double CentreStopLimit(double stop_station, double vehicle_length,
                              const LaneEndGuardParams& params = {}) {
  return stop_station - 0.5 * vehicle_length - params.stop_margin_m;
}

/// The acceleration to hold instead of control.a for `hold_s` seconds: control.a if the ego can
/// still stop (braking at -limits.a_min) before the stop point after holding it, or if it is
/// leaving the lane before the stop point; else the constant deceleration that stops the front
/// stop_margin_m before the stop point (at most -limits.a_min; -limits.a_min when even that is
/// too little). `stop_station` is LaneStopStation of state.lane.
double GuardedAcceleration(const Road& road, const EgoState& state, const EgoControl& control,
                           double hold_s, double stop_station, double vehicle_length,
                           const VehicleLimits& limits, const LaneEndGuardParams& params = {});

}  // namespace merge
