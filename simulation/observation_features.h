#pragma once
// A planning call's Observation as fixed-size feature arrays (issue 21): what the Python
// environment returns and what a Python planner receives, so a policy trained in the env plans
// in run_experiment on the same numbers. Three arrays, row-major, every column named below:
//  - ego (kEgoFeatures): the ego's exact state, in the map frame and in its lane's coordinates;
//  - vehicles (K x kVehicleFeatures): the K measured vehicles nearest to the ego (centre to
//    centre), nearest first, in lane coordinates (their nearest lane, and relative to the ego's
//    projection on that lane); rows beyond the vehicles in sensing range are zero (present = 0);
//  - lanes (2 x M x kLaneFeatures): M points of the ego's lane (row 0) and of the target lane
//    (row 1) ahead of the ego every `lane_sample_spacing` metres, in the ego's body frame;
//    points past a lane's end are zero (valid = 0).
// Units SI; angles in radians. Lengths that may be unbounded (a lane that does not end) are
// capped at kFeatureDistanceCap so every value is finite.

#include <array>
#include <vector>

#include "simulation/observation.h"

namespace merge {

struct ObservationFeatureSettings {
  int nearest_vehicles = 8;           ///< K
  int lane_samples = 10;              ///< M
  double lane_sample_spacing = 10.0;  ///< [m] between lane points, the first at the ego's p
};

inline constexpr double kFeatureDistanceCap = 1000.0;  ///< [m]

inline constexpr int kEgoFeatures = 16;
/// Column names of ObservationFeatures::ego.
///  x, y [m], heading [rad] (map frame), v [m/s], a [m/s^2] and dtheta [rad] (the control being
///  held), lane (index), p, d [m] (in that lane), lane_width [m] at p, lane_length [m],
///  dist_to_lane_end [m] (lane_length - p for a lane that ends, else the cap), in_target_lane
///  (0/1), target_lane (index), target_offset [m] (the ego's lateral offset from the target
///  lane's centreline, d_des of the paper's r_change), time [s].
const std::array<const char*, kEgoFeatures>& EgoFeatureNames();

inline constexpr int kVehicleFeatures = 11;
/// Column names of one row of ObservationFeatures::vehicles.
///  present (0/1), track_id, lane (its nearest lane), p, d [m] (in that lane), dp, dd [m] (its
///  p, d minus the ego's projected on that lane: ahead and left positive),
///  v [m/s] (measured velocity along its lane), heading [rad] (relative to its lane),
///  length, width [m].
const std::array<const char*, kVehicleFeatures>& VehicleFeatureNames();

inline constexpr int kLaneFeatures = 7;
/// Column names of one point of ObservationFeatures::lanes.
///  valid (0/1), ds [m] (along the lane from the ego's projection), x, y [m] (ego body frame:
///  x forward, y left), heading [rad] (relative to the ego's), width [m], curvature [1/m].
const std::array<const char*, kLaneFeatures>& LaneFeatureNames();

struct ObservationFeatures {
  std::array<double, kEgoFeatures> ego{};
  std::vector<double> vehicles;  ///< K x kVehicleFeatures
  std::vector<double> lanes;     ///< 2 x M x kLaneFeatures
};

/// Encodes `observation` (its road must be set). Throws std::invalid_argument for K < 0, M < 0
/// or a spacing <= 0.
ObservationFeatures EncodeObservation(const Observation& observation,
                                      const ObservationFeatureSettings& settings);

}  // namespace merge
