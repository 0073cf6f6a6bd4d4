#pragma once
// A lane as the paper's Topology Discretization defines it: a chain of successive lanelets in
// driving direction, stored as its two boundaries (cubic splines in arc length) with a derived
// centreline. Provides the paper's mappings:
//   phi(p)      Position(p)       centreline point at arc length p            [m]
//   psi(p)      Heading(p)        unit tangent of the centreline               [-]
//   kappa(p)    Curvature(p)      signed curvature, left turn positive         [1/m]
//   w(p)        Width(p)          full lane width (left to right boundary)     [m]
//   lambda(p,d) ToGlobal(p, d)    phi(p) + d * rot90(psi(p)), d left positive  [m]
//   epsilon(x)  Project(x)        arc length of the nearest centreline point   [m]
//   d(x)        SignedDistance(x) signed distance from the centreline, left +  [m]
// All coordinates are in the recording's local metric frame (UTM minus origin).

#include <cstdint>
#include <string>
#include <vector>

#include "models/cubic_spline.h"

namespace merge {

/// Result of projecting a global point onto a lane.
struct LanePoint {
  double p = 0.0;  ///< arc length along the centreline [m], clamped to [0, length]
  double d = 0.0;  ///< signed lateral offset, left of the driving direction positive [m]
};

/// A lanelet's share of a lane: which lanelet covers which interval of p.
struct LaneletSpan {
  std::int64_t lanelet_id = 0;
  double from_p = 0.0;  ///< [m]
  double to_p = 0.0;    ///< [m]
};

class Lane {
 public:
  /// Step of the precomputed lookup tables (position, heading, curvature, width) used on the
  /// planner's hot path. 0.5 m keeps interpolation error far below a centimetre on highway
  /// curvature (R >= 100 m).
  static constexpr double kTableStep = 0.5;

  /// Builds a lane from its boundaries, given in driving direction as matched lanelet chains:
  /// left_chains[i] and right_chains[i] are the left and right bound points of the i-th lanelet,
  /// spans carry the lanelet ids (their p ranges are filled in here). Throws
  /// std::invalid_argument if a chain has fewer than two points or the counts differ.
  Lane(int index, std::vector<std::vector<Vec2>> left_chains,
       std::vector<std::vector<Vec2>> right_chains, std::vector<std::int64_t> lanelet_ids);

  /// Convenience for a lane that is a single lanelet (tests, synthetic roads).
  static Lane FromBoundaries(int index, std::vector<Vec2> left, std::vector<Vec2> right,
                             std::int64_t lanelet_id = 0);

  int index() const { return index_; }
  double length() const { return length_; }
  const std::vector<LaneletSpan>& lanelets() const { return spans_; }
  /// The lanelet covering p (the last one for p >= length).
  std::int64_t LaneletAt(double p) const;
  const LaneletSpan& SpanAt(double p) const;

  // Exact spline evaluations (p is clamped to [0, length]).
  Vec2 Position(double p) const;
  Vec2 Heading(double p) const;
  double Curvature(double p) const;
  double Width(double p) const;
  Vec2 ToGlobal(double p, double d) const;
  /// Heading angle atan2(psi_y, psi_x) [rad].
  double HeadingAngle(double p) const;

  // Table lookups (linear interpolation at kTableStep) for hot loops; agree with the exact
  // versions to well below 1 mm on highway geometry. p is clamped to [0, length]; a NaN p reads
  // the table at p = 0.
  Vec2 PositionFast(double p) const;
  Vec2 HeadingFast(double p) const;
  double CurvatureFast(double p) const;
  double WidthFast(double p) const;
  Vec2 ToGlobalFast(double p, double d) const;

  /// epsilon and d together: coarse search over the table, then Newton refinement on the spline.
  /// Robust for points far from the lane (never NaN; finite for |xy| up to 1e300); p is clamped
  /// to [0, length]. A non-finite xy (NaN or inf component) is not projected: the result is the
  /// defined value {p = 0, d = 0} (check xy.allFinite() where that matters).
  LanePoint Project(const Vec2& xy) const;
  /// As Project, searching only near hint_p (+- search_radius); for tracking a moving vehicle.
  /// A non-finite hint_p or a NaN / negative search_radius searches the whole lane (= Project);
  /// a non-finite xy gives {p = hint_p clamped to [0, length], d = 0}.
  LanePoint ProjectNear(const Vec2& xy, double hint_p, double search_radius = 20.0) const;
  double SignedDistance(const Vec2& xy) const { return Project(xy).d; }

  const CubicSpline2D& left_boundary() const { return left_; }
  const CubicSpline2D& right_boundary() const { return right_; }
  const CubicSpline2D& centreline() const { return centre_; }

 private:
  LanePoint RefineProjection(const Vec2& xy, double p0) const;
  std::size_t TableIndex(double p, double* fraction) const;

  int index_ = 0;
  double length_ = 0.0;
  CubicSpline2D left_;
  CubicSpline2D right_;
  CubicSpline2D centre_;   // in arc length of the centreline
  CubicSpline1D width_;    // w(p)
  std::vector<LaneletSpan> spans_;
  // Lookup tables at kTableStep.
  std::vector<Vec2> table_position_;
  std::vector<Vec2> table_heading_;
  std::vector<double> table_curvature_;
  std::vector<double> table_width_;
};

}  // namespace merge
