#include "planners/common/merge_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace merge {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTableStep = 2.0;     // [m]
constexpr double kTableBehind = 20.0;  // [m]
constexpr double kTableAhead = 500.0;  // [m]

// The side of `lane` on which `target` lies at the ego's position: a direct neighbour if there is
// one, else by the sign of the ego's offset from the target lane's centreline.
Side SideTowards(const Road& road, int lane, const EgoObservation& ego, int target) {
  if (road.NeighborAt(lane, Side::kLeft, ego.state.p) == target) return Side::kLeft;
  if (road.NeighborAt(lane, Side::kRight, ego.state.p) == target) return Side::kRight;
  const LanePoint in_target = road.lane(target).Project(ego.position);
  return in_target.d <= 0.0 ? Side::kLeft : Side::kRight;
}
}  // namespace

double UsableLaneEnd(const Lane& lane, double from_p, double min_width) {
  double p = lane.length();
  while (p > from_p && lane.WidthFast(p) < min_width) p -= Lane::kTableStep;
  return std::max(p, from_p);
}

MergeScene::MergeScene(const Observation& observation, int target_lane,
                       const MergeSceneParams& params)
    : road_(observation.road),
      deadline_(kInf),
      deadline_in_next_(kInf),
      change_from_(kInf) {
  if (road_ == nullptr) throw std::invalid_argument("MergeScene: observation without a road");
  const Road& road = *road_;
  const EgoObservation& ego = observation.ego;
  source_ = ego.state.lane;
  target_ = target_lane;
  if (source_ < 0 || source_ >= road.num_lanes() || target_ < 0 || target_ >= road.num_lanes()) {
    throw std::invalid_argument("MergeScene: ego lane or target lane is not a lane of the road");
  }
  next_ = source_;
  if (source_ != target_) {
    side_ = SideTowards(road, source_, ego, target_);
    // The next lane: the neighbour towards the target at the ego's p, else the first one ahead.
    std::optional<int> next = road.NeighborAt(source_, side_, ego.state.p);
    if (!next) {
      double best = kInf;
      for (const NeighborInterval& interval : road.neighbors(source_)) {
        if (interval.side == side_ && interval.to_p > ego.state.p && interval.from_p < best) {
          best = interval.from_p;
          next = interval.neighbor;
        }
      }
    }
    next_ = next.value_or(target_);
    source_ends_ = road.attributes(source_).ends;
    const Lane& lane = road.lane(source_);
    double interval_end = -kInf;
    for (const NeighborInterval& interval : road.neighbors(source_)) {
      if (interval.side != side_ || interval.neighbor != next_ || !interval.change_allowed ||
          interval.to_p < ego.state.p) {
        continue;
      }
      interval_end = std::max(interval_end, interval.to_p);
      change_from_ = std::min(change_from_, interval.from_p);
    }
    if (source_ends_) {
      deadline_ = UsableLaneEnd(lane, ego.state.p, ego.width + params.usable_width_margin);
    }
    if (interval_end > -kInf && (source_ends_ || interval_end < lane.length())) {
      deadline_ = std::min(deadline_, interval_end);
    }
    // The source centreline's image in the next lane, for ToNext.
    const Lane& next_lane = road.lane(next_);
    table_p0_ = std::max(0.0, ego.state.p - kTableBehind);
    const double table_p1 = std::min(lane.length(), ego.state.p + kTableAhead);
    double hint = road.MapToLane(source_, table_p0_, 0.0, next_).p;
    for (double p = table_p0_; p <= table_p1 + 1e-9; p += kTableStep) {
      const LanePoint image = next_lane.ProjectNear(lane.PositionFast(p), hint, 30.0);
      hint = image.p;
      table_p_.push_back(image.p);
      table_d_.push_back(image.d);
    }
    if (std::isfinite(deadline_)) deadline_in_next_ = ToNext(deadline_, 0.0).p;
  }
  source_vehicles_ = VehiclesInLane(road.lane(source_), observation.others, params.lane_overlap,
                                    params.lateral_anticipation);
  if (next_ != source_) {
    next_vehicles_ = VehiclesInLane(road.lane(next_), observation.others, params.lane_overlap,
                                    params.lateral_anticipation);
  }
  gaps_ = EnumerateGaps(next_ != source_ ? next_vehicles_ : source_vehicles_);
  obstacles_.reserve(observation.others.size());
  for (const VehicleMeasurement& m : observation.others) {
    PredictedObstacle obstacle;
    obstacle.track_id = m.track_id;
    const LanePoint point = road.ProjectToNearestLane(m.position, &obstacle.lane);
    if (obstacle.lane < 0) continue;
    obstacle.p = point.p;
    obstacle.d = point.d;
    obstacle.v = std::max(0.0, m.velocity.dot(road.lane(obstacle.lane).HeadingFast(point.p)));
    obstacle.length = m.length;
    obstacle.width = m.width;
    obstacles_.push_back(obstacle);
  }
}

const std::vector<LaneVehicle>& MergeScene::VehiclesOf(int lane) const {
  if (lane == source_) return source_vehicles_;
  if (lane == next_) return next_vehicles_;
  return none_;
}

bool MergeScene::ChangeAllowedAt(double p) const {
  return needs_change() && road_->ChangeTargetAt(source_, side_, p) == next_;
}

LanePoint MergeScene::ToNext(double p, double d) const {
  const double x = (p - table_p0_) / kTableStep;
  if (table_p_.size() < 2 || !(x >= 0.0) || x > static_cast<double>(table_p_.size() - 1)) {
    return road_->MapToLane(source_, p, d, next_);
  }
  const std::size_t i = std::min(static_cast<std::size_t>(x), table_p_.size() - 2);
  const double f = x - static_cast<double>(i);
  return LanePoint{(1.0 - f) * table_p_[i] + f * table_p_[i + 1],
                   (1.0 - f) * table_d_[i] + f * table_d_[i + 1] + d};
}

}  // namespace merge
