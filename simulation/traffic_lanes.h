#pragma once
// Where a lane of the road ends beside a lane that continues (an on-ramp's acceleration lane) and
// the merge deadline on it: what the reactive traffic model's drivers brake for (a virtual stopped
// obstacle at the deadline, traffic_model.h) and what the driver calibration counts among a
// recorded vehicle's leaders (driver_calibration.h), so that both see the same obstacle.

#include <vector>

#include "models/road.h"

namespace merge {

struct LaneEnd {
  bool dead_end = false;  ///< ends beside a continuing lane
  Side to_continuation = Side::kLeft;
  double deadline = 0.0;  ///< [m along the lane]
};

/// Per lane of `road`: a lane ends beside a continuing lane when its last change-allowed interval
/// reaches to within 30 m of its end and the neighbour continues at least 50 m beyond; its deadline
/// is the end of that interval or where the lane gets narrower than `usable_lane_width`, whichever
/// comes first.
std::vector<LaneEnd> FindLaneEnds(const Road& road, double usable_lane_width);

}  // namespace merge
