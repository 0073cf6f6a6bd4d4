#include "planners/pomdp_abt/lane_tables.h"

#include <algorithm>
#include <cmath>

namespace merge {
namespace {

// Radius of the incremental projection search between successive table points [m], and how
// often (in table points) a full search re-anchors it.
constexpr double kNearRadius = 10.0;
constexpr std::size_t kFullSearchEvery = 100;

}  // namespace

LaneTables::LaneTables(const Road& road) : road_(&road), num_lanes_(road.num_lanes()) {
  intervals_.resize(static_cast<std::size_t>(2 * num_lanes_));
  for (int lane = 0; lane < num_lanes_; ++lane) {
    for (const NeighborInterval& n : road.neighbors(lane)) {
      intervals_[Slot(lane, n.side)].push_back(
          Interval{n.from_p, n.to_p, n.neighbor, n.change_allowed});
    }
  }

  projection_.resize(static_cast<std::size_t>(num_lanes_ * num_lanes_));
  for (int from = 0; from < num_lanes_; ++from) {
    const Lane& a = road.lane(from);
    const std::size_t size =
        static_cast<std::size_t>(std::floor(a.length() / Lane::kTableStep)) + 2;
    for (int to = 0; to < num_lanes_; ++to) {
      if (to == from) continue;
      const Lane& b = road.lane(to);
      std::vector<double>& table = projection_[static_cast<std::size_t>(from * num_lanes_ + to)];
      table.resize(size);
      double previous = 0.0;
      for (std::size_t k = 0; k < size; ++k) {
        const Vec2 x = a.Position(std::min(a.length(), static_cast<double>(k) * Lane::kTableStep));
        LanePoint best;
        if (k == 0 || k % kFullSearchEvery == 0) {
          best = b.Project(x);
          if (k > 0) {
            const LanePoint near = b.ProjectNear(x, previous, kNearRadius);
            if ((b.Position(near.p) - x).squaredNorm() < (b.Position(best.p) - x).squaredNorm()) {
              best = near;
            }
          }
        } else {
          best = b.ProjectNear(x, previous, kNearRadius);
        }
        table[k] = best.p;
        previous = best.p;
      }
    }
  }
}

LanePoint LaneTables::Map(int from, double p, double d, int to) const {
  if (from == to) return {p, d};
  const Lane& a = road_->lane(from);
  const Lane& b = road_->lane(to);
  const std::vector<double>& table = projection_[static_cast<std::size_t>(from * num_lanes_ + to)];
  const Vec2 x = a.ToGlobalFast(p, d);
  const double scaled = std::clamp(p, 0.0, a.length()) / Lane::kTableStep;
  std::size_t k = static_cast<std::size_t>(scaled);
  if (k + 1 >= table.size()) k = table.size() - 2;
  const double f = scaled - static_cast<double>(k);
  double q = (1.0 - f) * table[k] + f * table[k + 1];
  // Gauss-Newton on |phi_b(q) - x|^2: exact in one step on a straight lane.
  for (int iteration = 0; iteration < 2; ++iteration) {
    const Vec2 offset = x - b.PositionFast(q);
    q = std::clamp(q + offset.dot(b.HeadingFast(q)), 0.0, b.length());
  }
  const Vec2 heading = b.HeadingFast(q);
  const Vec2 offset = x - b.PositionFast(q);
  return {q, -offset.x() * heading.y() + offset.y() * heading.x()};
}

}  // namespace merge
