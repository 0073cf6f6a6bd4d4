#pragma once
// The one gap enumerator (issue 16): the gaps of a target lane between consecutive vehicles,
// shared by idm_mobil, pdm_rules, mpc and ompl_sst, and the rule planners' question of when the
// ego can first be inside a gap's window.

#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "planners/common/lane_traffic.h"

namespace merge {

/// A vehicle of the target lane as the enumerator needs it: the caller's index and its p.
struct GapMember {
  int index = -1;  ///< the caller's index of the vehicle (into its own list)
  double p = 0.0;  ///< centre along the target lane [m]
};

/// A gap between two consecutive target-lane vehicles by p: `follower` behind, `leader` ahead
/// (the caller's indices), -1 where the gap is open to the rear (behind the last vehicle) or to
/// the front (ahead of the first). `rank` counts the gaps from the rear: 0 behind the rearmost
/// vehicle, n ahead of the frontmost.
struct Gap {
  int follower = -1;
  int leader = -1;
  int rank = 0;
};

/// The n + 1 gaps of n vehicles, from the rear to the front (ties in p ordered by index, so the
/// result does not depend on the members' order). An empty lane has one gap open both ways.
std::vector<Gap> EnumerateGaps(std::vector<GapMember> members);

/// EnumerateGaps for vehicles already in a lane's p order (VehiclesInLane): indices into it.
std::vector<Gap> EnumerateGaps(const std::vector<LaneVehicle>& sorted_vehicles);

/// The p-window of the ego's centre (target-lane coordinates) inside a gap at time t of the
/// constant-speed prediction, keeping `lag` [m] bumper gap behind to the follower and `lead` [m]
/// ahead to the leader: lo = p_F(t) + (L_F + L)/2 + lag, hi = p_L(t) - (L_L + L)/2 - lead,
/// -/+ infinity where the gap is open.
struct GapWindow {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool Empty() const { return !(lo <= hi); }
};
GapWindow WindowAt(const std::vector<LaneVehicle>& vehicles, const Gap& gap, double t,
                   double ego_length, double lead, double lag);

/// The ego's longitudinal reach: from p0 at v0, accelerating at most a_max up to v_max and
/// braking at most a_brake (< 0, to a stop), its p after t lies in [Low(t), High(t)].
struct LongitudinalReach {
  double p0 = 0.0, v0 = 0.0;
  double a_max = 1.5, a_brake = -2.0, v_max = 36.0;
  double Low(double t) const;
  double High(double t) const;
};

/// The earliest time tau on a grid of `step` [s] in [0, horizon] at which the window of `gap` at
/// prediction time t0 + tau is non-empty, meets the ego's reach after tau and lies (its lo)
/// before `p_limit`; +infinity if none. The lead / lag gaps depend on where the ego would be (a
/// forced merge accepts smaller gaps further down the lane): `required(p)` gives {lead, lag} [m]
/// for an ego centre at next-lane p, evaluated where the ego's reach ends at each time (the most
/// urgent point it could be at; the acceptance rule decides at the time itself).
double EarliestAlignment(const std::vector<LaneVehicle>& vehicles, const Gap& gap,
                         const LongitudinalReach& reach, double ego_length,
                         const std::function<std::pair<double, double>(double)>& required,
                         double p_limit, double horizon, double step, double t0 = 0.0);

}  // namespace merge
