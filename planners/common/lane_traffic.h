#pragma once
// The other vehicles as a rule-based planner sees them in one lane (lane coordinates of that
// lane, models/lane.h), predicted at constant speed along it. One definition for idm_mobil,
// pdm_rules and the rollouts that seed ompl_sst.

#include <vector>

#include "models/lane.h"
#include "simulation/observation.h"

namespace merge {

/// A vehicle in one lane: its centre's p along the lane and its speed along the lane.
struct LaneVehicle {
  int track_id = -1;
  double p = 0.0;       ///< centre [m along the lane]
  double v = 0.0;       ///< speed along the lane [m/s], >= 0
  double length = 4.5;  ///< [m]
  double width = 1.8;   ///< [m]

  /// Constant-speed prediction of p, t [s] after the observation.
  double PAt(double t) const { return p + v * t; }
};

/// The vehicles of `others` in `lane`: the projection lies strictly inside the lane's extent and
/// the rectangle reaches at least `overlap` [m] into the lane's corridor,
///   |d| - W/2 < w(p)/2 - overlap
/// (so a vehicle straddling two lanes is in both), now or -- moving sideways at its measured
/// lateral speed -- within `anticipation` [s] (a vehicle cutting in counts as a leader before it
/// arrives). Speed: velocity . lane heading, at least 0. Sorted by p (ties by track id), so
/// neighbours and gaps follow from the order.
std::vector<LaneVehicle> VehiclesInLane(const Lane& lane,
                                        const std::vector<VehicleMeasurement>& others,
                                        double overlap, double anticipation = 0.0);

/// Bumper-to-bumper gap from a rear vehicle (centre p_rear, length l_rear) to a front one [m].
inline double BumperGap(double p_rear, double l_rear, double p_front, double l_front) {
  return (p_front - p_rear) - 0.5 * (l_rear + l_front);
}

/// The nearest vehicles ahead of (centre p >= p) and behind position p, at time t of the
/// constant-speed prediction; nullptr where there is none. `vehicles` need not be sorted.
struct LaneNeighbours {
  const LaneVehicle* leader = nullptr;
  const LaneVehicle* follower = nullptr;
};
LaneNeighbours NeighboursAt(const std::vector<LaneVehicle>& vehicles, double p, double t = 0.0);

}  // namespace merge
