#pragma once
// Collision and road-bound tests of the reference paper (Formal Problem Definition: overlap of the
// vehicles' bounding rectangles; Reward Function: "bounds exceeded").
// Everything here is allocation-free and meant for the planner's hot loop. The FCL reference
// implementation of the overlap query is in models/collision_fcl.h.

#include "models/road.h"
#include "models/vehicle_models.h"

namespace merge {

/// A vehicle's bounding rectangle in the road's local frame.
struct OrientedBox {
  Vec2 center = Vec2::Zero();  ///< rectangle centre [m]
  double heading = 0.0;        ///< direction of the length axis, CCW from x [rad]
  double length = 0.0;         ///< full extent along the heading [m], >= 0
  double width = 0.0;          ///< full extent across the heading [m], >= 0
};

/// The same rectangle with its length axis as a unit vector (cos, sin of the heading): for hot
/// loops that already hold the direction as a vector (a lane's heading), saving the atan2 and the
/// sine and cosine that OrientedBox costs.
struct AxisBox {
  Vec2 center = Vec2::Zero();  ///< rectangle centre [m]
  Vec2 axis = Vec2::UnitX();   ///< unit vector along the length [-]
  double length = 0.0;         ///< [m], >= 0
  double width = 0.0;          ///< [m], >= 0
};

/// The bounding rectangle of a vehicle of the given size at `pose`.
inline OrientedBox BoxAt(const VehiclePose& pose, double length, double width) {
  return OrientedBox{pose.position, pose.heading, length, width};
}

/// Separating-axis test on the four edge normals of the two rectangles. Rectangles are closed:
/// boxes that only touch overlap. A bounding-circle pre-test rejects distant pairs without
/// trigonometry.
bool BoxesOverlap(const OrientedBox& a, const OrientedBox& b);
/// BoxesOverlap for rectangles given by unit axes; equal to the OrientedBox test up to rounding.
bool BoxesOverlap(const AxisBox& a, const AxisBox& b);

/// Signed separating-axis margin [m]: max over the four edge normals n of
/// |n . (c_b - c_a)| - (r_a(n) + r_b(n)). Positive: the boxes are separated and the value is a
/// lower bound on their distance (equal to it unless the nearest features are two corners).
/// <= 0: they overlap and -margin is the penetration depth (the shortest translation that
/// separates them). BoxesOverlap(a, b) == (BoxSeparation(a, b) <= 0).
double BoxSeparation(const OrientedBox& a, const OrientedBox& b);

/// Which road bound, if any, the ego's rectangle exceeds.
enum class RoadBound { kInside, kLeftExceeded, kRightExceeded };
const char* ToString(RoadBound bound);

/// The paper's bound test (Reward Function, "bounds exceeded"):
///   +-[d_0 + W_0 cos(dtheta) + L_0 sin(dtheta)] > w_mu0, only on a side with no neighbour lane.
/// Our reading, in consistent half sizes: the bracket is the lateral offset of the rectangle's
/// outermost corner, and d is measured from the centreline while w is the full lane width, so
///   left:   d + (W/2)|cos dtheta| + (L/2)|sin dtheta| >  w/2   (if the left side is bounded)
///   right: -d + (W/2)|cos dtheta| + (L/2)|sin dtheta| >  w/2   (if the right side is bounded)
/// i.e. the rectangle reaches past the lane's outer boundary (the paper's full W_0, L_0, w and a
/// single sign of sin would test the far side of the car wrongly and let it leave the road by up
/// to half a lane). d, dtheta [m, rad] as in EgoState/EgoControl; vehicle_length/width [m] are the
/// full L_0/W_0; lane_width the full w(p) [m]. Checked left first.
RoadBound CheckLaneBounds(double d, double dtheta, double vehicle_length, double vehicle_width,
                          double lane_width, bool left_bounded, bool right_bounded);

/// CheckLaneBounds for the ego on `road`: a side is bounded where the ego's lane has no neighbour
/// lane at p (Road::NeighborAt, whether or not a change is allowed there: a solid line is a traffic
/// rule, not the road's edge). Uses the lane's width table (WidthFast).
RoadBound CheckRoadBounds(const Road& road, const EgoState& state, double dtheta,
                          double vehicle_length, double vehicle_width);

}  // namespace merge
