#include "simulation/recorded_locations.h"

namespace merge {

LaneOfLanelet LanesOfLanelets(const Road& road) {
  LaneOfLanelet lane_of;
  for (const Lane& lane : road.lanes()) {
    for (const LaneletSpan& span : lane.lanelets()) lane_of[span.lanelet_id] = lane.index();
  }
  return lane_of;
}

LanePoint LocateOnRoad(const Road& road, const LaneOfLanelet& lane_of, const TrackRow& row,
                       int* lane) {
  const Vec2 xy(row.x_center, row.y_center);
  for (std::size_t i = 0; i < row.lanelet_id.size(); ++i) {
    const auto it = lane_of.find(row.lanelet_id[i]);
    if (it == lane_of.end()) continue;
    const Lane& candidate = road.lane(it->second);
    double hint = 0.0;
    for (const LaneletSpan& span : candidate.lanelets()) {
      if (span.lanelet_id == row.lanelet_id[i]) {
        hint = span.from_p + (i < row.lon_lanelet_pos.size() ? row.lon_lanelet_pos[i] : 0.0);
      }
    }
    *lane = it->second;
    return candidate.ProjectNear(xy, hint, 15.0);
  }
  return road.ProjectToNearestLane(xy, lane);
}

}  // namespace merge
