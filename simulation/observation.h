#pragma once
// What a planner sees at a planning call (issue 3, "Observation"): the ego's exact state, the
// paper's noisy measurement of every other vehicle within sensing range, the road and the target
// lane. Frames and units: the recording's local metric frame (UTM minus origin), SI units.

#include <vector>

#include "models/road.h"
#include "models/vehicle_models.h"

namespace merge {

/// The paper's measurement of a non-ego vehicle (Formal Problem Definition / Observation Model):
/// position p_i, velocity vector v_i, unit heading theta_i, width W_i and length L_i. Position and
/// velocity carry Gaussian noise with the configured covariance R; the heading is a unit vector.
struct VehicleMeasurement {
  int track_id = -1;                ///< recording track id (stable across a run)
  Vec2 position = Vec2::Zero();     ///< centre [m]
  Vec2 velocity = Vec2::Zero();     ///< [m/s]
  Vec2 heading = Vec2(1.0, 0.0);    ///< unit heading vector
  double width = 0.0;               ///< [m]
  double length = 0.0;              ///< [m]
};

/// The ego's exact state (paper assumption (ii): known perfectly).
struct EgoObservation {
  EgoState state;                 ///< p, d, v, lane (Frenet, in state.lane)
  Vec2 position = Vec2::Zero();   ///< [m]
  double heading = 0.0;           ///< yaw [rad]
  double dtheta = 0.0;            ///< heading minus lane heading: the control being held [rad]
  double a = 0.0;                 ///< longitudinal acceleration being held [m/s^2]
  double length = 4.5;            ///< [m]
  double width = 2.0;             ///< [m]
};

/// Vehicle limits applied by the simulator to every control (clamped; clamps are counted).
struct VehicleLimits {
  double a_min = -4.0;                 ///< [m/s^2]
  double a_max = 2.0;                  ///< [m/s^2]
  double dtheta_max = 5.0 * 3.14159265358979323846 / 180.0;  ///< |dtheta| bound [rad]
};

struct Observation {
  double time = 0.0;                          ///< since scenario start [s]
  EgoObservation ego;
  std::vector<VehicleMeasurement> others;     ///< vehicles within sensing range, any order
  const Road* road = nullptr;                 ///< the scenario's road; outlives the run
  int target_lane = -1;                       ///< mu_des: index into road->lanes()
  VehicleLimits limits;                       ///< what the simulator will clamp to
  double control_period = 1.0;                ///< [s] until the next planning call
};

}  // namespace merge
