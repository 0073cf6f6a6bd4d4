#pragma once
// One planning call's view of a merge for the rule-based planners (issue 16): the ego's lane
// (the source), the lane it changes into next on its way to the target lane, where that change
// must be done by, and the vehicles of both lanes with a constant-speed prediction. Built once
// per call; the merge policy and its rollouts read it at any time offset t without projecting
// again (a rollout of 8 s costs microseconds per step).

#include <optional>
#include <vector>

#include "models/road.h"
#include "planners/common/gaps.h"
#include "planners/common/lane_traffic.h"
#include "simulation/observation.h"

namespace merge {

struct MergeSceneParams {
  double lane_overlap = 0.3;         ///< LaneVehicle membership, see VehiclesInLane [m]
  double lateral_anticipation = 1.0;  ///< ... also if there within this [s] (cut-ins)
  double usable_width_margin = 0.3;  ///< a lane is usable while w >= ego width + this [m]
};

/// A vehicle for collision checks: on the lane nearest to it, with its offset from that lane's
/// centre kept constant, moving at constant speed along the lane.
struct PredictedObstacle {
  int track_id = -1;
  int lane = 0;
  double p = 0.0, d = 0.0, v = 0.0;
  double length = 4.5, width = 1.8;
};

class MergeScene {
 public:
  /// Throws std::invalid_argument when the observation has no road or its lanes are invalid.
  MergeScene(const Observation& observation, int target_lane, const MergeSceneParams& params);

  const Road& road() const { return *road_; }
  int source_lane() const { return source_; }
  int target_lane() const { return target_; }
  /// The lane of the next change towards the target (its neighbour on side()); equals
  /// source_lane() when the ego is in the target lane.
  int next_lane() const { return next_; }
  bool needs_change() const { return next_ != source_; }
  /// The side of the source lane on which the next lane lies (when needs_change()).
  Side side() const { return side_; }
  /// Source-lane p by which the change into next_lane must have crossed: the smaller of the end
  /// of the source lane's usable part and the end of the last change-allowed interval towards
  /// the next lane; +infinity if the source lane does not end and the interval does not either.
  double deadline() const { return deadline_; }
  /// True when the source lane ends (a merge lane): the ego must stop before deadline().
  bool source_ends() const { return source_ends_; }
  /// Source-lane p from which a change towards next_lane is allowed: the start of the first
  /// allowed interval that has not ended behind the ego (+infinity if none). Urgency is measured
  /// from here.
  double change_from() const { return change_from_; }
  /// deadline() mapped into the next lane's p.
  double deadline_in_next() const { return deadline_in_next_; }

  /// Vehicles in the source / next lane, sorted by p (lane coordinates of that lane).
  const std::vector<LaneVehicle>& source_vehicles() const { return source_vehicles_; }
  const std::vector<LaneVehicle>& next_vehicles() const { return next_vehicles_; }
  /// The vehicles of `lane` if it is the source or the next lane, else an empty list.
  const std::vector<LaneVehicle>& VehiclesOf(int lane) const;
  /// The next lane's gaps (indices into next_vehicles()), from the rear.
  const std::vector<Gap>& gaps() const { return gaps_; }
  /// Every observed vehicle, for collision checks.
  const std::vector<PredictedObstacle>& obstacles() const { return obstacles_; }

  /// True if a change from the source towards the next lane is allowed at source p.
  bool ChangeAllowedAt(double p) const;
  /// Source-lane coordinates mapped into the next lane: interpolated from a table of the source
  /// centreline's image (every 2 m from 20 m behind the ego to 500 m ahead; d carried over as an
  /// offset, exact for parallel lanes), Road::MapToLane outside it.
  LanePoint ToNext(double p, double d) const;

 private:
  const Road* road_ = nullptr;
  int source_ = 0, target_ = 0, next_ = 0;
  Side side_ = Side::kLeft;
  double deadline_, deadline_in_next_, change_from_;
  bool source_ends_ = false;
  std::vector<LaneVehicle> source_vehicles_, next_vehicles_, none_;
  std::vector<Gap> gaps_;
  double table_p0_ = 0.0;
  std::vector<double> table_p_, table_d_;  // the source centre at table_p0_ + 2 i in the next lane
  std::vector<PredictedObstacle> obstacles_;
};

/// The last p such that `lane` is at least min_width wide from p to its end (scanning back from
/// the end in the lane's table steps); from_p if it is narrower everywhere ahead.
double UsableLaneEnd(const Lane& lane, double from_p, double min_width);

}  // namespace merge
