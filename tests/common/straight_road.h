#pragma once
// A straight two-lane road for the traffic tests and benchmarks: one definition for
// tests/simulation/traffic_model_test.cc, tests/metrics/realism_test.cc and
// benchmarks/traffic_benchmark.cc. Lane 0 (right) has its centreline at y = 0, lane 1 (left) at
// y = lane_width; p = x in [0, length]; changes allowed everywhere.

#include <utility>
#include <vector>

#include "models/road.h"

namespace merge::testing {

inline Road StraightTwoLaneRoad(double length, double lane_width = 3.75) {
  std::vector<Vec2> right, middle, left;
  for (double x = 0.0; x <= length; x += 10.0) {
    right.emplace_back(x, -0.5 * lane_width);
    middle.emplace_back(x, 0.5 * lane_width);
    left.emplace_back(x, 1.5 * lane_width);
  }
  std::vector<Lane> lanes;
  lanes.push_back(Lane::FromBoundaries(0, middle, right, 100));
  lanes.push_back(Lane::FromBoundaries(1, left, middle, 101));
  std::vector<std::vector<NeighborInterval>> neighbors(2);
  neighbors[0].push_back(NeighborInterval{Side::kLeft, 1, 0.0, lanes[0].length(), true});
  neighbors[1].push_back(NeighborInterval{Side::kRight, 0, 0.0, lanes[1].length(), true});
  return Road(std::move(lanes), std::vector<LaneAttributes>(2), std::move(neighbors));
}

}  // namespace merge::testing
