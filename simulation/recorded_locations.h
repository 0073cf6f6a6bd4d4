#pragma once
// Where a recorded vehicle is on the road: the lane of its recorded lanelet (the recording's own
// lane assignment, read by id) and its lane coordinates by projection. Shared by the scenario
// loader (simulator.cc) and the driver calibration (driver_calibration.cc), so that both see a
// recorded vehicle in the same lane at the same place.

#include <cstdint>
#include <unordered_map>

#include "models/road.h"
#include "recordings/recording.h"

namespace merge {

/// Lanelet id -> lane index of every lanelet of the road's lanes.
using LaneOfLanelet = std::unordered_map<std::int64_t, int>;
LaneOfLanelet LanesOfLanelets(const Road& road);

/// The lane and lane coordinates of a recorded vehicle: the lane of its first recorded lanelet if
/// that lanelet is in the map (hinting the projection with lonLaneletPos), else the nearest lane.
/// *lane is -1 for a non-finite position.
LanePoint LocateOnRoad(const Road& road, const LaneOfLanelet& lane_of, const TrackRow& row,
                       int* lane);

}  // namespace merge
