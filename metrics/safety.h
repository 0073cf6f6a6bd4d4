#pragma once
// Surrogate safety measures on one simulation step: time to collision of two oriented boxes under
// constant-velocity projection, and bumper-to-bumper gaps to the nearest vehicles in a lane.

#include <limits>
#include <vector>

#include "models/collision.h"
#include "simulation/trace.h"

namespace merge {

/// Time to collision [s] of two rectangles moving at constant velocity: the smallest
/// tau = i * step_s, i = 0, 1, ..., floor(horizon_s / step_s), at which the boxes translated by
/// velocity * tau overlap (BoxesOverlap: touching counts; headings are kept). 0 if they overlap
/// now, +infinity if they do not overlap at any step up to horizon_s. Velocities in the road's
/// frame [m/s]. A bounding-circle closest-approach test skips pairs that cannot meet within the
/// horizon. The answer is the grid step at or after the true contact time, so it overestimates the
/// continuous TTC by less than step_s (and misses contacts shorter than one step, which needs a
/// relative speed above the boxes' extent / step_s, i.e. > 40 m/s for cars at 0.1 s).
double TimeToCollision(const OrientedBox& a, const Vec2& velocity_a, const OrientedBox& b,
                       const Vec2& velocity_b, double horizon_s, double step_s);

/// The nearest vehicles ahead and behind a vehicle in one lane.
struct LaneNeighbors {
  static constexpr double kNone = std::numeric_limits<double>::infinity();
  /// Bumper-to-bumper gap to the leader [m]: min over vehicles in the lane whose centre is ahead
  /// (p_o >= p) of (p_o - p) - (length + length_o) / 2; negative when the boxes overlap along the
  /// lane; +inf if there is none.
  double leader_gap_m = kNone;
  int leader_track_id = -1;
  /// Gap to the follower [m]: min over vehicles whose centre is behind (p_o < p) of
  /// (p - p_o) - (length + length_o) / 2; +inf if there is none.
  double follower_gap_m = kNone;
  int follower_track_id = -1;
};

/// The leader and follower of a vehicle of `length` [m] at arc length p [m] on `lane` among
/// `others` (AgentSample::lane and ::p, the same lane's arc length). Vehicles in other lanes and
/// off every lane (lane -1) are ignored; lane < 0 gives no neighbours.
LaneNeighbors NeighborsInLane(int lane, double p, double length,
                              const std::vector<AgentSample>& others);

}  // namespace merge
