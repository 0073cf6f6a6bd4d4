#pragma once
// The hand-made on-ramp the planner tests and benchmarks drive on, and a noise-free observation
// of it: one definition for tests/planners/*_test.cc and benchmarks/mpc_benchmark.cc.
//
// Lane 0: merge lane x in [0, 300], left boundary y = 0, right boundary y = -3.75 narrowing
// smoothly over the last 60 m to y = -0.5 (lane ends, on-ramp). Lane 1: target lane to its left,
// x in [-100, 800], so its p is x + 100. Change 0 -> 1 allowed for p >= 40 m (solid line before).
// OnRampOptions varies what the tests differ in (a straight merge lane, the dashed line's start).

#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "models/road.h"
#include "models/vehicle_models.h"
#include "simulation/observation.h"

namespace merge::testing {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kLaneWidth = 3.75;
inline constexpr double kMergeLength = 300.0;  // [m] along x; the last kTaper metres narrow
inline constexpr double kTaper = 60.0;
inline constexpr double kDashedFrom = 40.0;      // change allowed on the merge lane from here [m]
inline constexpr double kTargetStartX = -100.0;  // lane 1's p is x + 100
inline constexpr double kEgoLength = 4.5;
inline constexpr double kEgoWidth = 2.0;

struct OnRampOptions {
  double taper_m = kTaper;          ///< narrowing at the merge lane's end; 0: full width to the end
  double sample_step_m = 5.0;       ///< spacing of the merge lane's boundary points
  double dashed_from_m = kDashedFrom;  ///< change 0 -> 1 allowed from here; 0: everywhere
  bool target_change_allowed = false;  ///< change 1 -> 0 allowed (lane 1's right interval)
  bool is_onramp = true;               ///< lane 0's LaneAttributes::is_onramp
};

inline Road OnRamp(const OnRampOptions& options = {}) {
  const double taper = options.taper_m;
  std::vector<Vec2> left0, right0, left1, right1;
  for (double x = 0.0; x <= kMergeLength + 1e-9; x += options.sample_step_m) {
    left0.emplace_back(x, 0.0);
    double y = -kLaneWidth;
    if (taper > 0.0 && x > kMergeLength - taper) {
      const double s = (x - (kMergeLength - taper)) / taper;
      y += (kLaneWidth - 0.5) * 0.5 * (1.0 - std::cos(kPi * s));
    }
    right0.emplace_back(x, y);
  }
  for (double x = kTargetStartX; x <= 800.0 + 1e-9; x += 10.0) {
    left1.emplace_back(x, kLaneWidth);
    right1.emplace_back(x, 0.0);
  }
  std::vector<Lane> lanes;
  lanes.push_back(Lane::FromBoundaries(0, left0, right0, 10));
  lanes.push_back(Lane::FromBoundaries(1, left1, right1, 11));
  const double merge_p = lanes[0].length();
  std::vector<std::vector<NeighborInterval>> neighbors(2);
  const double dashed_from = options.dashed_from_m;
  if (dashed_from > 0.0) {
    neighbors[0].push_back(NeighborInterval{Side::kLeft, 1, 0.0, dashed_from, false});
  }
  neighbors[0].push_back(NeighborInterval{Side::kLeft, 1, dashed_from, merge_p, true});
  neighbors[1].push_back(NeighborInterval{Side::kRight, 0, -kTargetStartX,
                                          -kTargetStartX + merge_p,
                                          options.target_change_allowed});
  std::vector<LaneAttributes> attributes(2);
  attributes[0].ends = true;
  attributes[0].is_onramp = options.is_onramp;
  return Road(std::move(lanes), std::move(attributes), std::move(neighbors));
}

/// A vehicle driving at constant speed along the centreline of its lane.
struct Agent {
  int id = 0;
  int lane = 1;
  double p = 0.0;  ///< [m] along `lane`
  double v = 0.0;  ///< [m/s]
  double length = 4.5;
  double width = 1.8;
};

/// What the simulator would give the planner: the exact ego state and pose (a kEgoLength x
/// kEgoWidth vehicle), the held control, and every agent measured without noise; target lane 1.
inline Observation ObserveAt(const Road& road, double t, const EgoState& ego,
                             const EgoControl& held, const std::vector<Agent>& agents,
                             double period) {
  Observation obs;
  obs.time = t;
  obs.ego.state = ego;
  const VehiclePose pose = EgoGlobalPose(road, ego, held.dtheta);
  obs.ego.position = pose.position;
  obs.ego.heading = pose.heading;
  obs.ego.dtheta = held.dtheta;
  obs.ego.a = held.a;
  obs.ego.length = kEgoLength;
  obs.ego.width = kEgoWidth;
  for (const Agent& agent : agents) {
    const Lane& lane = road.lane(agent.lane);
    VehicleMeasurement m;
    m.track_id = agent.id;
    m.position = lane.Position(agent.p);
    m.heading = lane.Heading(agent.p);
    m.velocity = agent.v * m.heading;
    m.length = agent.length;
    m.width = agent.width;
    obs.others.push_back(m);
  }
  obs.road = &road;
  obs.target_lane = 1;
  obs.control_period = period;
  return obs;
}

}  // namespace merge::testing
