#include "models/collision.h"

#include <algorithm>
#include <cmath>

namespace merge {
namespace {

// The two rectangles in the frame quantities SAT needs.
struct SatSetup {
  Vec2 t;                     // centre offset b - a
  double ca, sa, cb, sb;      // cos / sin of the headings
  double abs_c, abs_s;        // |cos|, |sin| of the relative heading
  double hla, hwa, hlb, hwb;  // half lengths / widths
};

inline SatSetup Setup(const Vec2& t, double ca, double sa, double cb, double sb, double la,
                      double wa, double lb, double wb) {
  SatSetup s;
  s.t = t;
  s.ca = ca;
  s.sa = sa;
  s.cb = cb;
  s.sb = sb;
  s.abs_c = std::abs(s.ca * s.cb + s.sa * s.sb);  // u_a . u_b
  s.abs_s = std::abs(s.sa * s.cb - s.ca * s.sb);  // |u_a . n_b| = |n_a . u_b|
  s.hla = 0.5 * la;
  s.hwa = 0.5 * wa;
  s.hlb = 0.5 * lb;
  s.hwb = 0.5 * wb;
  return s;
}

inline SatSetup Setup(const OrientedBox& a, const OrientedBox& b) {
  return Setup(b.center - a.center, std::cos(a.heading), std::sin(a.heading), std::cos(b.heading),
               std::sin(b.heading), a.length, a.width, b.length, b.width);
}


// Margins |t . axis| - (r_a + r_b) on the four edge normals u_a, n_a, u_b, n_b
// (u = (cos, sin) along the length, n = (-sin, cos) across it).
inline double MarginUa(const SatSetup& s) {
  return std::abs(s.t.x() * s.ca + s.t.y() * s.sa) - (s.hla + s.hlb * s.abs_c + s.hwb * s.abs_s);
}
inline double MarginNa(const SatSetup& s) {
  return std::abs(-s.t.x() * s.sa + s.t.y() * s.ca) - (s.hwa + s.hlb * s.abs_s + s.hwb * s.abs_c);
}
inline double MarginUb(const SatSetup& s) {
  return std::abs(s.t.x() * s.cb + s.t.y() * s.sb) - (s.hlb + s.hla * s.abs_c + s.hwa * s.abs_s);
}
inline double MarginNb(const SatSetup& s) {
  return std::abs(-s.t.x() * s.sb + s.t.y() * s.cb) - (s.hwb + s.hla * s.abs_s + s.hwa * s.abs_c);
}

// The SAT decision on a setup, after the bounding circles.
inline bool Overlap(const SatSetup& s) {
  if (MarginUa(s) > 0.0) return false;
  if (MarginNa(s) > 0.0) return false;
  if (MarginUb(s) > 0.0) return false;
  return MarginNb(s) <= 0.0;
}

}  // namespace

bool BoxesOverlap(const OrientedBox& a, const OrientedBox& b) {
  // Bounding circles: (r_a + r_b)^2 <= 2 (r_a^2 + r_b^2) = (L_a^2 + W_a^2 + L_b^2 + W_b^2) / 2.
  const Vec2 t = b.center - a.center;
  const double circle_bound =
      0.5 * (a.length * a.length + a.width * a.width + b.length * b.length + b.width * b.width);
  if (t.squaredNorm() > circle_bound) return false;
  return Overlap(Setup(a, b));
}

bool BoxesOverlap(const AxisBox& a, const AxisBox& b) {
  const Vec2 t = b.center - a.center;
  const double circle_bound =
      0.5 * (a.length * a.length + a.width * a.width + b.length * b.length + b.width * b.width);
  if (t.squaredNorm() > circle_bound) return false;
  return Overlap(Setup(t, a.axis.x(), a.axis.y(), b.axis.x(), b.axis.y(), a.length, a.width,
                       b.length, b.width));
}

double BoxSeparation(const OrientedBox& a, const OrientedBox& b) {
  const SatSetup s = Setup(a, b);
  return std::max(std::max(MarginUa(s), MarginNa(s)), std::max(MarginUb(s), MarginNb(s)));
}

const char* ToString(RoadBound bound) {
  switch (bound) {
    case RoadBound::kInside:
      return "inside";
    case RoadBound::kLeftExceeded:
      return "left_exceeded";
    case RoadBound::kRightExceeded:
      return "right_exceeded";
  }
  return "unknown";
}

RoadBound CheckLaneBounds(double d, double dtheta, double vehicle_length, double vehicle_width,
                          double lane_width, bool left_bounded, bool right_bounded) {
  // Lateral half extent of the rectangle: offset of its outermost corner from its centre.
  const double half_extent = 0.5 * vehicle_width * std::abs(std::cos(dtheta)) +
                             0.5 * vehicle_length * std::abs(std::sin(dtheta));
  const double half_lane = 0.5 * lane_width;
  if (left_bounded && d + half_extent > half_lane) return RoadBound::kLeftExceeded;
  if (right_bounded && -d + half_extent > half_lane) return RoadBound::kRightExceeded;
  return RoadBound::kInside;
}

RoadBound CheckRoadBounds(const Road& road, const EgoState& state, double dtheta,
                          double vehicle_length, double vehicle_width) {
  const bool left_bounded = !road.NeighborAt(state.lane, Side::kLeft, state.p).has_value();
  const bool right_bounded = !road.NeighborAt(state.lane, Side::kRight, state.p).has_value();
  if (!left_bounded && !right_bounded) return RoadBound::kInside;
  return CheckLaneBounds(state.d, dtheta, vehicle_length, vehicle_width,
                         road.lane(state.lane).WidthFast(state.p), left_bounded, right_bounded);
}

}  // namespace merge
