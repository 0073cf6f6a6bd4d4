#include "simulation/traffic_lanes.h"

#include <algorithm>

namespace merge {
namespace {

constexpr double kEndReach = 30.0;         // [m]
constexpr double kMinContinuation = 50.0;  // [m]

}  // namespace

std::vector<LaneEnd> FindLaneEnds(const Road& road, double usable_lane_width) {
  std::vector<LaneEnd> ends(static_cast<std::size_t>(road.num_lanes()));
  for (int l = 0; l < road.num_lanes(); ++l) {
    LaneEnd& info = ends[l];
    const Lane& lane = road.lane(l);
    if (!road.attributes(l).ends) continue;
    for (const Side side : {Side::kLeft, Side::kRight}) {
      const NeighborInterval* last = nullptr;
      for (const NeighborInterval& interval : road.neighbors(l)) {
        if (interval.side == side && interval.change_allowed &&
            (last == nullptr || interval.to_p > last->to_p)) {
          last = &interval;
        }
      }
      if (last == nullptr || last->to_p < lane.length() - kEndReach) continue;
      const LanePoint end = road.MapToLane(l, lane.length(), 0.0, last->neighbor);
      if (road.lane(last->neighbor).length() - end.p < kMinContinuation) continue;
      double usable = lane.length();
      while (usable > 0.0 && lane.WidthFast(usable) < usable_lane_width) {
        usable -= Lane::kTableStep;
      }
      info.dead_end = true;
      info.to_continuation = side;
      info.deadline = std::min(last->to_p, usable);
    }
  }
  return ends;
}

}  // namespace merge
