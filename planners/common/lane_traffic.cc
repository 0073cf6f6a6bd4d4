#include "planners/common/lane_traffic.h"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace merge {

std::vector<LaneVehicle> VehiclesInLane(const Lane& lane,
                                        const std::vector<VehicleMeasurement>& others,
                                        double overlap) {
  std::vector<LaneVehicle> vehicles;
  for (const VehicleMeasurement& m : others) {
    const LanePoint point = lane.Project(m.position);
    if (!(point.p > 0.0 && point.p < lane.length())) continue;  // outside the lane's extent
    const double half_width = 0.5 * lane.WidthFast(point.p);
    if (std::abs(point.d) - 0.5 * m.width >= half_width - overlap) continue;
    const double v_along = m.velocity.dot(lane.HeadingFast(point.p));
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
