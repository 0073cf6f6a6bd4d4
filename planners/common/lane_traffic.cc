#include "planners/common/lane_traffic.h"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace merge {

std::vector<LaneVehicle> VehiclesInLane(const Lane& lane,
                                        const std::vector<VehicleMeasurement>& others,
                                        double overlap, double anticipation) {
  std::vector<LaneVehicle> vehicles;
  for (const VehicleMeasurement& m : others) {
    const LanePoint point = lane.Project(m.position);
    if (!(point.p > 0.0 && point.p < lane.length())) continue;  // outside the lane's extent
    const double half_width = 0.5 * lane.WidthFast(point.p);
    const Vec2 heading = lane.HeadingFast(point.p);
    // Lateral speed towards the lane's left (the lane's normal), so d moves by it.
    const double v_lateral = m.velocity.dot(Vec2(-heading.y(), heading.x()));
    const double d_ahead = point.d + v_lateral * anticipation;
    // In the lane while the centre is nearer to the centreline than this.
    const double limit = half_width - overlap + 0.5 * m.width;
    const bool now = std::abs(point.d) < limit;
    const bool soon = anticipation > 0.0 && std::abs(d_ahead) < limit;
    if (!now && !soon) continue;
    const double v_along = m.velocity.dot(heading);
    vehicles.push_back(LaneVehicle{m.track_id, point.p, std::max(0.0, v_along), m.length,
                                   m.width});
  }
  std::sort(vehicles.begin(), vehicles.end(), [](const LaneVehicle& a, const LaneVehicle& b) {
    return std::tie(a.p, a.track_id) < std::tie(b.p, b.track_id);
  });
  return vehicles;
}

LaneNeighbours NeighboursAt(const std::vector<LaneVehicle>& vehicles, double p, double t) {
  LaneNeighbours result;
  double best_ahead = 0.0, best_behind = 0.0;
  for (const LaneVehicle& vehicle : vehicles) {
    const double q = vehicle.PAt(t);
    if (q >= p) {
      if (result.leader == nullptr || q < best_ahead) {
        result.leader = &vehicle;
        best_ahead = q;
      }
    } else if (result.follower == nullptr || q > best_behind) {
      result.follower = &vehicle;
      best_behind = q;
    }
  }
  return result;
}

}  // namespace merge
