#pragma once
// Road geometry for the POMDP model's inner loop, precomputed once per road so that a model step
// needs table lookups only (no spline solves, no projection searches):
//  - per lane and side, the neighbour intervals of models/road.h as flat arrays (the paper's "mu
//    has left at p" and the bound test's "no left or right neighbour lane");
//  - per ordered pair of lanes (mu, nu), the projection epsilon_nu(phi_mu(p)) of mu's centreline
//    onto nu at every Lane::kTableStep, from which the paper's lane mapping
//    (p', d') = (epsilon_nu, d_nu)(lambda_mu(p, d)) is evaluated by two Gauss-Newton steps on nu's
//    lookup tables (Lane::PositionFast / HeadingFast). On highway geometry this agrees with the
//    exact Road::MapToLane to well below a millimetre (tests/planners/merging_model_test.cc).

#include <cstdint>
#include <vector>

#include "models/road.h"

namespace merge {

class LaneTables {
 public:
  /// Precomputes the tables of `road`, which must outlive this object.
  explicit LaneTables(const Road& road);

  const Road& road() const { return *road_; }
  int num_lanes() const { return num_lanes_; }

  /// The neighbour on `side` of `lane` at p into which a change is allowed, or -1
  /// (Road::ChangeTargetAt).
  int ChangeTarget(int lane, Side side, double p) const {
    for (const Interval& interval : intervals_[Slot(lane, side)]) {
      if (interval.change_allowed && p >= interval.from_p && p <= interval.to_p) {
        return interval.neighbor;
      }
    }
    return -1;
  }

  /// True if `lane` has any neighbour lane on `side` at p (Road::NeighborAt).
  bool HasNeighbor(int lane, Side side, double p) const {
    for (const Interval& interval : intervals_[Slot(lane, side)]) {
      if (p >= interval.from_p && p <= interval.to_p) return true;
    }
    return false;
  }

  /// epsilon_to(lambda_from(p, d)) and d_to of the same point: lane coordinates on `to` of the
  /// point at (p, d) on `from` [m]. p' is clamped to [0, length of `to`] as Lane::Project does.
  LanePoint Map(int from, double p, double d, int to) const;

 private:
  struct Interval {
    double from_p = 0.0;
    double to_p = 0.0;
    int neighbor = -1;
    bool change_allowed = false;
  };
  std::size_t Slot(int lane, Side side) const {
    return static_cast<std::size_t>(2 * lane + (side == Side::kLeft ? 0 : 1));
  }

  const Road* road_;
  int num_lanes_ = 0;
  std::vector<std::vector<Interval>> intervals_;  // [2 * lane + side]
  // projection_[from * num_lanes + to][k] = epsilon_to(phi_from(k * kTableStep)) [m]
  std::vector<std::vector<double>> projection_;
};

}  // namespace merge
