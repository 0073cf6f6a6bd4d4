#include "models/lane.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace merge {
namespace {

constexpr double kCentreKnotSpacing = 2.0;  // [m]  // [m]  // [m]  // [m]  // [m]

// Left normal of a unit heading: the paper's [0 -1; 1 0] psi.
Vec2 LeftNormal(const Vec2& heading) { return {-heading.y(), heading.x()}; }

// Arc-length knots of a polyline (chord length), the parametrisation CubicSpline2D uses, with
// duplicate points kept at the same knot so that chain joints can be found by index.
std::vector<double> ChordKnots(const std::vector<Vec2>& points) {
  std::vector<double> knots(points.size(), 0.0);
  for (std::size_t i = 1; i < points.size(); ++i) {
    knots[i] = knots[i - 1] + (points[i] - points[i - 1]).norm();
  }
  return knots;
}

// Concatenates chains, dropping a joint point repeated at the start of the next chain. Returns
// the knot (chord arc length) of each chain's first and last point on the joined polyline.
std::vector<Vec2> JoinChains(const std::vector<std::vector<Vec2>>& chains,
                             std::vector<std::pair<double, double>>* chain_ranges) {
  std::vector<Vec2> joined;
  std::vector<std::pair<std::size_t, std::size_t>> index_ranges;
  for (const auto& chain : chains) {
    std::size_t first = joined.size();
    for (std::size_t k = 0; k < chain.size(); ++k) {
      if (!joined.empty() && (chain[k] - joined.back()).norm() < 1e-9) {
        if (k == 0) first = joined.size() - 1;
        continue;
      }
      joined.push_back(chain[k]);
    }
    index_ranges.emplace_back(first, joined.size() - 1);
  }
  const std::vector<double> knots = ChordKnots(joined);
  chain_ranges->clear();
  for (const auto& [first, last] : index_ranges) {
    chain_ranges->emplace_back(knots[first], knots[last]);
  }
  return joined;
}

}  // namespace

Lane::Lane(int index, std::vector<std::vector<Vec2>> left_chains,
           std::vector<std::vector<Vec2>> right_chains, std::vector<std::int64_t> lanelet_ids)
    : index_(index) {
  if (left_chains.empty() || left_chains.size() != right_chains.size() ||
      lanelet_ids.size() != left_chains.size()) {
    throw std::invalid_argument("Lane " + std::to_string(index) +
                                ": need as many left chains, right chains and lanelet ids, got " +
                                std::to_string(left_chains.size()) + ", " +
                                std::to_string(right_chains.size()) + ", " +
                                std::to_string(lanelet_ids.size()));
  }
  for (std::size_t i = 0; i < left_chains.size(); ++i) {
    if (left_chains[i].size() < 2 || right_chains[i].size() < 2) {
      throw std::invalid_argument("Lane " + std::to_string(index) + ": lanelet " +
                                  std::to_string(lanelet_ids[i]) +
                                  " has fewer than two points on a bound");
    }
  }
  std::vector<std::pair<double, double>> left_ranges, right_ranges;
  left_ = CubicSpline2D(JoinChains(left_chains, &left_ranges));
  right_ = CubicSpline2D(JoinChains(right_chains, &right_ranges));

  // Derived centreline: per lanelet, match the two bounds by their normalised arc length (exact
  // for concentric arcs and parallel lines) and take midpoints; about one sample per metre.
  std::vector<Vec2> centre_points;
  std::vector<double> sample_widths;
  std::vector<std::size_t> lanelet_first_sample;
  for (std::size_t i = 0; i < left_chains.size(); ++i) {
    const auto [l0, l1] = left_ranges[i];
    const auto [r0, r1] = right_ranges[i];
    const double longest = std::max(l1 - l0, r1 - r0);
    const int samples = std::max(2, static_cast<int>(std::ceil(longest / 1.0)) + 1);
    lanelet_first_sample.push_back(centre_points.empty() ? 0 : centre_points.size() - 1);
    for (int k = 0; k < samples; ++k) {
      if (i > 0 && k == 0) continue;  // shared with the previous lanelet's last sample
      const double t = static_cast<double>(k) / (samples - 1);
      const Vec2 left_point = left_.Position(l0 + t * (l1 - l0));
      const Vec2 right_point = right_.Position(r0 + t * (r1 - r0));
      centre_points.push_back(0.5 * (left_point + right_point));
      sample_widths.push_back((left_point - right_point).norm());
    }
  }
  // Fit the centreline, then resample it at uniform true arc length so that p is arc length.
  const CubicSpline2D rough(centre_points);
  std::vector<double> rough_param{0.0}, true_length{0.0};
  {
    const double rough_length = rough.length();
    const int steps = std::max(1, static_cast<int>(std::ceil(rough_length / 0.05)));
    Vec2 previous = rough.Position(0.0);
    for (int k = 1; k <= steps; ++k) {
      const double s = rough_length * k / steps;
      const Vec2 point = rough.Position(s);
      rough_param.push_back(s);
      true_length.push_back(true_length.back() + (point - previous).norm());
      previous = point;
    }
  }
  length_ = true_length.back();
  auto rough_param_at_length = [&](double p) {
    const auto it = std::lower_bound(true_length.begin(), true_length.end(), p);
    if (it == true_length.begin()) return 0.0;
    if (it == true_length.end()) return rough_param.back();
    const std::size_t j = static_cast<std::size_t>(it - true_length.begin());
    const double f =
        (p - true_length[j - 1]) / std::max(1e-12, true_length[j] - true_length[j - 1]);
    return rough_param[j - 1] + f * (rough_param[j] - rough_param[j - 1]);
  };
  // Knots every ~2 m: dense enough for tapers and ramps, sparse enough that the metre-scale
  // noise of the derived midpoints does not show in the curvature (error ~ noise / h^2).
  const int knots = std::max(2, static_cast<int>(std::ceil(length_ / kCentreKnotSpacing)) + 1);
  std::vector<Vec2> uniform_points;
  uniform_points.reserve(knots);
  for (int k = 0; k < knots; ++k) {
    uniform_points.push_back(rough.Position(rough_param_at_length(length_ * k / (knots - 1))));
  }
  centre_ = CubicSpline2D(uniform_points);
  length_ = centre_.length();

  // Width and lanelet spans as functions of p: the centre samples' arc length, rescaled from the
  // rough parametrisation.
  const std::vector<double> centre_knots = ChordKnots(centre_points);
  const double scale = length_ / std::max(1e-12, centre_knots.back());
  std::vector<double> width_p, width_values;
  for (std::size_t k = 0; k < centre_knots.size(); ++k) {
    const double p = centre_knots[k] * scale;
    if (!width_p.empty() && p <= width_p.back() + 1e-9) continue;
    width_p.push_back(p);
    width_values.push_back(sample_widths[k]);
  }
  if (width_p.size() < 2) {
    width_p = {0.0, length_};
    width_values = {sample_widths.front(), sample_widths.back()};
  }
  width_ = CubicSpline1D(width_p, width_values);
  for (std::size_t i = 0; i < lanelet_ids.size(); ++i) {
    const std::size_t first = lanelet_first_sample[i];
    const std::size_t last =
        (i + 1 < lanelet_ids.size()) ? lanelet_first_sample[i + 1] : centre_knots.size() - 1;
    spans_.push_back({lanelet_ids[i], centre_knots[first] * scale, centre_knots[last] * scale});
  }
  spans_.front().from_p = 0.0;
  spans_.back().to_p = length_;

  // Lookup tables for the hot path, uniform in p. The last entry may lie up to one step past
  // the end; there the spline extrapolates linearly, so interpolation stays uniform.
  const std::size_t table_size = static_cast<std::size_t>(std::floor(length_ / kTableStep)) + 2;
  table_position_.resize(table_size);
  table_heading_.resize(table_size);
  table_curvature_.resize(table_size);
  table_width_.resize(table_size);
  for (std::size_t k = 0; k < table_size; ++k) {
    const double p = k * kTableStep;
    table_position_[k] = centre_.Position(p);
    table_heading_[k] = Heading(p);
    table_curvature_[k] = Curvature(p);
    table_width_[k] = Width(p);
  }
}

Lane Lane::FromBoundaries(int index, std::vector<Vec2> left, std::vector<Vec2> right,
                          std::int64_t lanelet_id) {
  return Lane(index, {std::move(left)}, {std::move(right)}, {lanelet_id});
}

const LaneletSpan& Lane::SpanAt(double p) const {
  for (const LaneletSpan& span : spans_) {
    if (p < span.to_p) return span;
  }
  return spans_.back();
}

std::int64_t Lane::LaneletAt(double p) const { return SpanAt(p).lanelet_id; }

Vec2 Lane::Position(double p) const { return centre_.Position(std::clamp(p, 0.0, length_)); }

Vec2 Lane::Heading(double p) const {
  const Vec2 tangent = centre_.FirstDerivative(std::clamp(p, 0.0, length_));
  const double norm = tangent.norm();
  return norm > 1e-12 ? Vec2(tangent / norm) : Vec2(1.0, 0.0);
}

double Lane::Curvature(double p) const { return centre_.Curvature(std::clamp(p, 0.0, length_)); }

double Lane::Width(double p) const {
  return std::max(0.0, width_.Value(std::clamp(p, 0.0, length_)));
}

Vec2 Lane::ToGlobal(double p, double d) const { return Position(p) + d * LeftNormal(Heading(p)); }

double Lane::HeadingAngle(double p) const {
  const Vec2 heading = Heading(p);
  return std::atan2(heading.y(), heading.x());
}

std::size_t Lane::TableIndex(double p, double* fraction) const {
  // p > 0 is false for NaN: a NaN p reads the table at 0 instead of casting NaN to an index.
  const double scaled = (p > 0.0 ? std::min(p, length_) : 0.0) / kTableStep;
  std::size_t k = static_cast<std::size_t>(scaled);
  if (k + 1 >= table_position_.size()) k = table_position_.size() - 2;
  *fraction = scaled - static_cast<double>(k);
  return k;
}

Vec2 Lane::PositionFast(double p) const {
  double f;
  const std::size_t k = TableIndex(p, &f);
  return (1.0 - f) * table_position_[k] + f * table_position_[k + 1];
}

Vec2 Lane::HeadingFast(double p) const {
  double f;
  const std::size_t k = TableIndex(p, &f);
  const Vec2 blended = (1.0 - f) * table_heading_[k] + f * table_heading_[k + 1];
  return blended.normalized();
}

double Lane::CurvatureFast(double p) const {
  double f;
  const std::size_t k = TableIndex(p, &f);
  return (1.0 - f) * table_curvature_[k] + f * table_curvature_[k + 1];
}

double Lane::WidthFast(double p) const {
  double f;
  const std::size_t k = TableIndex(p, &f);
  return (1.0 - f) * table_width_[k] + f * table_width_[k + 1];
}

Vec2 Lane::ToGlobalFast(double p, double d) const {
  return PositionFast(p) + d * LeftNormal(HeadingFast(p));
}

LanePoint Lane::RefineProjection(const Vec2& xy, double p0) const {
  // Minimise f(p) = |C(p) - x|^2 / 2 on [p0 - step, p0 + step] by safeguarded Newton on
  // g(p) = (C(p) - x) . C'(p), falling back to bisection when Newton leaves the bracket or the
  // curvature term makes g' non-positive (far on the concave side).
  double lo = std::max(0.0, p0 - kTableStep);
  double hi = std::min(length_, p0 + kTableStep);
  auto g = [&](double p) { return (centre_.Position(p) - xy).dot(centre_.FirstDerivative(p)); };
  const double g_lo = g(lo);
  const double g_hi = g(hi);
  double p = p0;
  if (g_lo >= 0.0) {
    p = lo;  // minimum at (or before) the bracket start
  } else if (g_hi <= 0.0) {
    p = hi;
  } else {
    p = std::clamp(p0, lo, hi);
    for (int iteration = 0; iteration < 30; ++iteration) {
      const Vec2 offset = centre_.Position(p) - xy;
      const Vec2 d1 = centre_.FirstDerivative(p);
      const Vec2 d2 = centre_.SecondDerivative(p);
      const double value = offset.dot(d1);
      if (value < 0.0) lo = p; else hi = p;
      const double slope = d1.squaredNorm() + offset.dot(d2);
      double next = (slope > 1e-12) ? p - value / slope : 0.5 * (lo + hi);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (std::abs(next - p) < 1e-10) { p = next; break; }
      p = next;
    }
  }
  const Vec2 heading = Heading(p);
  return {p, (xy - Position(p)).dot(LeftNormal(heading))};
}

LanePoint Lane::Project(const Vec2& xy) const {
  if (!xy.allFinite()) return {0.0, 0.0};
  std::size_t best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < table_position_.size(); ++k) {
    const double distance = (table_position_[k] - xy).squaredNorm();
    if (distance < best_distance) {
      best_distance = distance;
      best = k;
    }
  }
  return RefineProjection(xy, std::min(length_, best * kTableStep));
}

LanePoint Lane::ProjectNear(const Vec2& xy, double hint_p, double search_radius) const {
  // No usable hint (NaN, +-inf) or radius (NaN, negative): search the whole lane.
  if (!std::isfinite(hint_p) || !(search_radius >= 0.0)) return Project(xy);
  if (!xy.allFinite()) return {std::clamp(hint_p, 0.0, length_), 0.0};
  const double from = std::clamp(hint_p - search_radius, 0.0, length_);
  const double to = std::clamp(hint_p + search_radius, 0.0, length_);
  const std::size_t first = static_cast<std::size_t>(from / kTableStep);
  const std::size_t last =
      std::min(table_position_.size() - 1, static_cast<std::size_t>(to / kTableStep) + 1);
  std::size_t best = first;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t k = first; k <= last; ++k) {
    const double distance = (table_position_[k] - xy).squaredNorm();
    if (distance < best_distance) {
      best_distance = distance;
      best = k;
    }
  }
  return RefineProjection(xy, std::min(length_, best * kTableStep));
}

}  // namespace merge
