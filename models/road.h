#pragma once
// The road: the set of m lanes and their neighbour relations as functions of p (paper,
// Topology Discretization: "neighbor lane relations at each lane segment").

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "models/lane.h"

namespace merge {

enum class Side { kLeft, kRight };
const char* ToString(Side side);

/// Over [from_p, to_p] of the owning lane, `neighbor` lies on `side`. A change is allowed when the
/// shared boundary is dashed (lanelet2 line_thin/line_thick dashed, or virtual).
struct NeighborInterval {
  Side side = Side::kLeft;
  int neighbor = -1;    ///< index of the neighbour lane in Road::lanes()
  double from_p = 0.0;  ///< [m] along the owning lane
  double to_p = 0.0;    ///< [m]
  bool change_allowed = false;
};

/// Static lane attributes read from the map.
struct LaneAttributes {
  bool ends = false;           ///< the lane ends with no successor (e.g. merge lane taper)
  bool is_onramp = false;       ///< lanelets tagged onramp / the merge lane
  bool is_offramp = false;      ///< lanelets tagged offramp (exit ramp, deceleration lane)
  bool is_interchange = false;  ///< lanelets tagged interchange (motorway-to-motorway connector)
  bool is_shoulder = false;     ///< emergency lane (hard shoulder)
  /// The lowest speed limit over the lane [m/s]; +infinity when there is none (speed_limit=none
  /// on every tagged lanelet, or no tag at all: speed_limit_tagged says which). Never 0.
  double speed_limit_mps = std::numeric_limits<double>::infinity();
  bool speed_limit_tagged = false;  ///< some lanelet of the lane has a speed_limit tag
};

class Road {
 public:
  Road() = default;
  /// Takes the lanes (indices must be 0..m-1 in order) and their neighbour intervals.
  Road(std::vector<Lane> lanes, std::vector<LaneAttributes> attributes,
       std::vector<std::vector<NeighborInterval>> neighbors);

  int num_lanes() const { return static_cast<int>(lanes_.size()); }
  const std::vector<Lane>& lanes() const { return lanes_; }
  const Lane& lane(int index) const { return lanes_.at(index); }
  const LaneAttributes& attributes(int index) const { return attributes_.at(index); }
  const std::vector<NeighborInterval>& neighbors(int lane) const { return neighbors_.at(lane); }

  /// The neighbour lane on `side` of `lane` at p, if any (regardless of whether a change is
  /// allowed there).
  std::optional<int> NeighborAt(int lane, Side side, double p) const;
  /// The neighbour lane on `side` at p into which a change is allowed ("mu has left at p").
  std::optional<int> ChangeTargetAt(int lane, Side side, double p) const;
  /// Maps lane coordinates (p, d) on `lane` into `other`: epsilon_other(lambda_lane(p, d)).
  /// Never NaN: a non-finite p or d gives {0, 0} (Lane::Project of a non-finite point).
  LanePoint MapToLane(int lane, double p, double d, int other) const;

  /// Index of the lane whose lanelet list contains lanelet_id, or nullopt.
  std::optional<int> LaneOfLanelet(std::int64_t lanelet_id) const;

  /// The lane whose centreline is nearest to xy among lanes where xy lies within the lane's
  /// half width (+ margin), or the nearest lane overall if none contains it. Never NaN: for a
  /// non-finite xy (or a road without lanes) *lane_index is set to -1 (the status "no lane")
  /// and {0, 0} is returned.
  LanePoint ProjectToNearestLane(const Vec2& xy, int* lane_index) const;

 private:
  std::vector<Lane> lanes_;
  std::vector<LaneAttributes> attributes_;
  std::vector<std::vector<NeighborInterval>> neighbors_;
};

}  // namespace merge
