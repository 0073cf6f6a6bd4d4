#include "models/road.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace merge {

const char* ToString(Side side) { return side == Side::kLeft ? "left" : "right"; }

Road::Road(std::vector<Lane> lanes, std::vector<LaneAttributes> attributes,
           std::vector<std::vector<NeighborInterval>> neighbors)
    : lanes_(std::move(lanes)),
      attributes_(std::move(attributes)),
      neighbors_(std::move(neighbors)) {
  if (attributes_.size() != lanes_.size() || neighbors_.size() != lanes_.size()) {
    throw std::invalid_argument("Road: need one attribute set and one neighbour list per lane");
  }
  for (std::size_t i = 0; i < lanes_.size(); ++i) {
    if (lanes_[i].index() != static_cast<int>(i)) {
      throw std::invalid_argument("Road: lane at position " + std::to_string(i) + " has index " +
                                  std::to_string(lanes_[i].index()));
    }
    for (const NeighborInterval& interval : neighbors_[i]) {
      if (interval.neighbor < 0 || interval.neighbor >= num_lanes() ||
          interval.neighbor == static_cast<int>(i) || !(interval.to_p >= interval.from_p)) {
        throw std::invalid_argument("Road: lane " + std::to_string(i) +
                                    " has an invalid neighbour interval");
      }
    }
  }
}

std::optional<int> Road::NeighborAt(int lane, Side side, double p) const {
  for (const NeighborInterval& interval : neighbors_.at(lane)) {
    if (interval.side == side && p >= interval.from_p && p <= interval.to_p) {
      return interval.neighbor;
    }
  }
  return std::nullopt;
}

std::optional<int> Road::ChangeTargetAt(int lane, Side side, double p) const {
  for (const NeighborInterval& interval : neighbors_.at(lane)) {
    if (interval.side == side && interval.change_allowed && p >= interval.from_p &&
        p <= interval.to_p) {
      return interval.neighbor;
    }
  }
  return std::nullopt;
}

LanePoint Road::MapToLane(int lane, double p, double d, int other) const {
  return lanes_.at(other).Project(lanes_.at(lane).ToGlobal(p, d));
}

std::optional<int> Road::LaneOfLanelet(std::int64_t lanelet_id) const {
  for (const Lane& lane : lanes_) {
    for (const LaneletSpan& span : lane.lanelets()) {
      if (span.lanelet_id == lanelet_id) return lane.index();
    }
  }
  return std::nullopt;
}

LanePoint Road::ProjectToNearestLane(const Vec2& xy, int* lane_index) const {
  // Prefer a lane that contains the point (|d| within half width, p strictly inside the lane);
  // among several, the one whose centre is nearest. Otherwise the lane nearest in distance.
  int inside_best = -1, any_best = -1;
  LanePoint inside_point, any_point;
  if (!xy.allFinite()) {  // documented status: no lane
    if (lane_index != nullptr) *lane_index = -1;
    return any_point;
  }
  double inside_distance = std::numeric_limits<double>::infinity();
  double any_distance = std::numeric_limits<double>::infinity();
  for (const Lane& lane : lanes_) {
    const LanePoint point = lane.Project(xy);
    const double distance = (lane.Position(point.p) - xy).norm();
    const bool interior = point.p > 0.0 && point.p < lane.length();
    if (interior && std::abs(point.d) <= 0.5 * lane.Width(point.p) && distance < inside_distance) {
      inside_distance = distance;
      inside_best = lane.index();
      inside_point = point;
    }
    // any_best < 0: a lane even when every distance overflows (|xy| near 1e300).
    if (any_best < 0 || distance < any_distance) {
      any_distance = distance;
      any_best = lane.index();
      any_point = point;
    }
  }
  if (lane_index != nullptr) *lane_index = inside_best >= 0 ? inside_best : any_best;
  return inside_best >= 0 ? inside_point : any_point;
}

}  // namespace merge
