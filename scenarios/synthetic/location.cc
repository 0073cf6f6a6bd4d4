#include "scenarios/synthetic/location.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <pugixml.hpp>
#include <sstream>
#include <stdexcept>

#include "recordings/lanelet2/road_builder.h"
#include "utilities/sampling.h"

namespace merge::synthetic {

using sampling::MinimumJerkBlend;
using sampling::MinimumJerkBlendSlope;
namespace {

// Reference line samples: from kReferenceFrom (virtual straight upstream) every kReferenceStep.
constexpr double kReferenceFrom = -2000.0;
constexpr double kReferenceStep = 0.5;
constexpr double kReferenceAfterEnd = 600.0;

}  // namespace

// ---- Location geometry --------------------------------------------------------------------------

double SyntheticLocation::CurveCurvature() const {
  // 1 / inf = 0: a straight road.
  return 1.0 / params_.curve_radius;
}

double SyntheticLocation::ReferenceCurvature(double s) const {
  const LocationParams& p = params_;
  const double k = CurveCurvature();
  if (s <= p.curve_in || s >= p.curve_end) return 0.0;
  if (s < p.curve_full) return k * (s - p.curve_in) / (p.curve_full - p.curve_in);
  if (s <= p.curve_out) return k;
  return k * (p.curve_end - s) / (p.curve_end - p.curve_out);
}

double SyntheticLocation::ReferenceHeading(double s) const {
  // Integral of the piecewise linear curvature (clothoid - arc - clothoid).
  const LocationParams& p = params_;
  const double k = CurveCurvature();
  const double a = p.curve_in, b = p.curve_full, c = p.curve_out, e = p.curve_end;
  double turned = 0.0;
  if (s <= a) {
    turned = 0.0;
  } else if (s <= b) {
    turned = k * (s - a) * (s - a) / (2.0 * (b - a));
  } else if (s <= c) {
    turned = k * (b - a) / 2.0 + k * (s - b);
  } else if (s <= e) {
    const double x = s - c;
    turned = k * (b - a) / 2.0 + k * (c - b) + k * (x - x * x / (2.0 * (e - c)));
  } else {
    turned = k * (b - a) / 2.0 + k * (c - b) + k * (e - c) / 2.0;
  }
  return p.start_heading + turned;
}

Vec2 SyntheticLocation::ReferencePoint(double s) const {
  const double x = (s - kReferenceFrom) / kReferenceStep;
  const double max_index = static_cast<double>(reference_points_.size() - 1);
  const double clamped = std::clamp(x, 0.0, max_index - 1e-9);
  const auto i = static_cast<std::size_t>(std::floor(clamped));
  const double t = x - static_cast<double>(i);  // may leave [0, 1] far outside: linear
  const double s0 = kReferenceFrom + kReferenceStep * static_cast<double>(i);
  const Vec2& p0 = reference_points_[i];
  const Vec2& p1 = reference_points_[i + 1];
  const double h0 = ReferenceHeading(s0);
  const double h1 = ReferenceHeading(s0 + kReferenceStep);
  const Vec2 m0 = kReferenceStep * Vec2(std::cos(h0), std::sin(h0));
  const Vec2 m1 = kReferenceStep * Vec2(std::cos(h1), std::sin(h1));
  if (t < 0.0 || t > 1.0) return (t < 0.0 ? p0 + t * m0 : p1 + (t - 1.0) * m1);
  // Cubic Hermite with the exact tangents.
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * p1 +
         (t3 - t2) * m1;
}

Vec2 SyntheticLocation::ToGlobal(double s, double d) const {
  const double h = ReferenceHeading(s);
  return ReferencePoint(s) + d * Vec2(-std::sin(h), std::cos(h));
}

double SyntheticLocation::CentreOffset(Corridor corridor, double s) const {
  const LocationParams& p = params_;
  const double w = p.lane_width;
  switch (corridor) {
    case Corridor::kLeftMain:
      return (p.num_main_lanes - 0.5) * w;
    case Corridor::kMiddleMain:
      return 1.5 * w;
    case Corridor::kRightMain:
      return 0.5 * w;
    case Corridor::kExit: {
      if (s <= p.exit_diverge()) return -0.5 * Width(corridor, s);
      const double u = (s - p.exit_diverge()) / p.exit_ramp_length;
      return -0.5 * w - p.exit_offset * MinimumJerkBlend(u);
    }
    case Corridor::kMerge: {
      if (s < p.accel_start) {
        const double u = (p.accel_start - s) / (p.accel_start - p.ramp_start);
        return -0.5 * w - p.ramp_offset * MinimumJerkBlend(u);
      }
      if (s <= p.taper_start) return -0.5 * w;
      return -0.5 * Width(corridor, s);
    }
    case Corridor::kShoulderUp:
    case Corridor::kShoulderDown:
      return -0.5 * p.shoulder_width;
  }
  return 0.0;
}

double SyntheticLocation::CentreSlope(Corridor corridor, double s) const {
  const LocationParams& p = params_;
  if (corridor == Corridor::kExit) {
    if (s > p.exit_diverge()) {
      const double u = (s - p.exit_diverge()) / p.exit_ramp_length;
      return -p.exit_offset * MinimumJerkBlendSlope(u) / p.exit_ramp_length;
    }
    if (s <= p.exit_start || s >= p.exit_start + p.exit_taper) return 0.0;
    return -0.5 * p.lane_width / p.exit_taper;
  }
  if (corridor != Corridor::kMerge) return 0.0;
  if (s < p.accel_start) {
    const double length = p.accel_start - p.ramp_start;
    const double u = (p.accel_start - s) / length;
    return p.ramp_offset * MinimumJerkBlendSlope(u) / length;
  }
  if (s <= p.taper_start || s >= p.taper_end) return 0.0;
  return 0.5 * p.lane_width / (p.taper_end - p.taper_start);
}

double SyntheticLocation::Width(Corridor corridor, double s) const {
  const LocationParams& p = params_;
  switch (corridor) {
    case Corridor::kMerge:
      if (s <= p.taper_start) return p.lane_width;
      if (s >= p.taper_end) return 0.0;
      return p.lane_width * (p.taper_end - s) / (p.taper_end - p.taper_start);
    case Corridor::kExit:
      if (s <= p.exit_start) return 0.0;
      if (s >= p.exit_start + p.exit_taper) return p.lane_width;
      return p.lane_width * (s - p.exit_start) / p.exit_taper;
    case Corridor::kShoulderUp:
    case Corridor::kShoulderDown:
      return p.shoulder_width;
    default:
      return p.lane_width;
  }
}

double SyntheticLocation::SimBegin(Corridor corridor) const {
  switch (corridor) {
    case Corridor::kShoulderUp:
      return 0.0;
    case Corridor::kShoulderDown:
      return params_.taper_end;
    case Corridor::kExit:
      return params_.exit_start;
    default:
      return -1000.0;
  }
}

double SyntheticLocation::SimEnd(Corridor corridor) const {
  switch (corridor) {
    case Corridor::kMerge:
      return params_.taper_end;
    case Corridor::kShoulderUp:
      return gore_nose_;
    case Corridor::kShoulderDown:
      return params_.has_exit() ? params_.exit_start : params_.road_length + 150.0;
    case Corridor::kExit:
      return params_.exit_end() + 100.0;  // beyond the map, so tracks leave it smoothly
    default:
      return params_.road_length + 150.0;
  }
}

double SyntheticLocation::MapBegin(Corridor corridor) const {
  switch (corridor) {
    case Corridor::kMerge:
      return params_.ramp_start;
    case Corridor::kShoulderDown:
      return params_.taper_end;
    case Corridor::kExit:
      return params_.exit_start;
    default:
      return 0.0;
  }
}

double SyntheticLocation::MapEnd(Corridor corridor) const {
  switch (corridor) {
    case Corridor::kMerge:
      return params_.taper_end;
    case Corridor::kShoulderUp:
      return gore_nose_;
    case Corridor::kShoulderDown:
      return params_.has_exit() ? params_.exit_start : params_.road_length;
    case Corridor::kExit:
      return params_.exit_end();
    default:
      return params_.road_length;
  }
}

SyntheticLocation::SyntheticLocation(const LocationParams& params) : params_(params) {
  const LocationParams& p = params_;
  if (!(p.ramp_start < p.accel_start && p.accel_start < p.taper_start &&
        p.taper_start < p.taper_end && p.taper_end < p.road_length && p.curve_in < p.curve_full &&
        p.curve_full <= p.curve_out && p.curve_out < p.curve_end && p.lane_width > 0 &&
        p.shoulder_width > 0 && p.ramp_offset > p.shoulder_width && p.node_spacing > 0 &&
        std::abs(p.curve_radius) >= 100.0 && (p.num_main_lanes == 2 || p.num_main_lanes == 3))) {
    throw std::invalid_argument("SyntheticLocation: inconsistent LocationParams");
  }
  if (p.has_exit() &&
      !(p.exit_start > p.taper_end + 20.0 && p.exit_taper > 0 && p.exit_parallel > 0 &&
        p.exit_ramp_length > 0 && p.exit_offset > p.shoulder_width &&
        p.exit_diverge() < p.road_length - 50.0 && p.exit_end() <= p.road_length)) {
    throw std::invalid_argument("SyntheticLocation: inconsistent exit in LocationParams");
  }
  main_lanes_ = {Corridor::kRightMain};
  if (p.num_main_lanes == 3) main_lanes_.push_back(Corridor::kMiddleMain);
  main_lanes_.push_back(Corridor::kLeftMain);
  drive_corridors_ = {Corridor::kLeftMain, Corridor::kRightMain, Corridor::kMerge};
  if (p.num_main_lanes == 3) drive_corridors_.push_back(Corridor::kMiddleMain);
  if (p.has_exit()) drive_corridors_.push_back(Corridor::kExit);
  // Reference line: Simpson integration of the heading.
  const double to = p.road_length + kReferenceAfterEnd;
  const auto n = static_cast<std::size_t>(std::ceil((to - kReferenceFrom) / kReferenceStep)) + 1;
  reference_points_.resize(n);
  // Index of s = 0 (kReferenceFrom is a multiple of the step).
  const auto i0 = static_cast<std::size_t>(std::llround(-kReferenceFrom / kReferenceStep));
  reference_points_[i0] = p.start_point;
  auto simpson = [&](double s0, double s1) {
    const double hm = ReferenceHeading(0.5 * (s0 + s1));
    const double ha = ReferenceHeading(s0), hb = ReferenceHeading(s1);
    const double h = s1 - s0;
    return Vec2(h / 6.0 * (std::cos(ha) + 4 * std::cos(hm) + std::cos(hb)),
                h / 6.0 * (std::sin(ha) + 4 * std::sin(hm) + std::sin(hb)));
  };
  for (std::size_t i = i0 + 1; i < n; ++i) {
    const double s1 = kReferenceFrom + kReferenceStep * static_cast<double>(i);
    reference_points_[i] = reference_points_[i - 1] + simpson(s1 - kReferenceStep, s1);
  }
  for (std::size_t i = i0; i-- > 0;) {
    const double s0 = kReferenceFrom + kReferenceStep * static_cast<double>(i);
    reference_points_[i] = reference_points_[i + 1] - simpson(s0, s0 + kReferenceStep);
  }
  // Gore nose: the ramp's left edge c(s) + w/2 reaches the shoulder's outer edge -shoulder_width.
  double lo = p.ramp_start, hi = p.accel_start;
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (CentreOffset(Corridor::kMerge, mid) + 0.5 * p.lane_width < -p.shoulder_width) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  gore_nose_ = lo;
  BuildMap();
}

std::int64_t SyntheticLocation::AddNode(const Vec2& xy) {
  const std::int64_t id = 1000 + static_cast<std::int64_t>(nodes_.size());
  nodes_.push_back({id, xy});
  return id;
}

std::int64_t SyntheticLocation::AddWay(const std::vector<std::int64_t>& node_ids,
                                       std::string type, std::string subtype) {
  const std::int64_t id = 1000 + static_cast<std::int64_t>(ways_.size());
  ways_.push_back({id, node_ids, std::move(type), std::move(subtype)});
  return id;
}

const SynthNode& SyntheticLocation::node(std::int64_t id) const {
  const std::int64_t index = id - 1000;
  if (index < 0 || index >= static_cast<std::int64_t>(nodes_.size())) {
    throw std::out_of_range("SyntheticLocation: no node " + std::to_string(id));
  }
  return nodes_[static_cast<std::size_t>(index)];
}

const SynthWay& SyntheticLocation::way(std::int64_t id) const {
  const std::int64_t index = id - 1000;
  if (index < 0 || index >= static_cast<std::int64_t>(ways_.size())) {
    throw std::out_of_range("SyntheticLocation: no way " + std::to_string(id));
  }
  return ways_[static_cast<std::size_t>(index)];
}

std::vector<Vec2> SyntheticLocation::BoundPoints(const SynthLanelet& lanelet, bool left) const {
  const SynthWay& w = way(left ? lanelet.left_way : lanelet.right_way);
  std::vector<Vec2> points;
  points.reserve(w.node_ids.size());
  for (std::int64_t id : w.node_ids) points.push_back(node(id).xy);
  return points;
}

const SynthLanelet& SyntheticLocation::LaneletAtStation(Corridor corridor, double s) const {
  const SynthLanelet* first = nullptr;
  const SynthLanelet* last = nullptr;
  for (const SynthLanelet& l : lanelets_) {
    if (l.corridor != corridor) continue;
    if (s >= l.from_s && s < l.to_s) return l;
    if (first == nullptr || l.from_s < first->from_s) first = &l;
    if (last == nullptr || l.to_s > last->to_s) last = &l;
  }
  if (first == nullptr) throw std::out_of_range("SyntheticLocation: corridor without lanelets");
  return s < first->from_s ? *first : *last;
}

namespace {
// Splits [a, b] into equal parts of at most max_length.
std::vector<double> Split(double a, double b, double max_length) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a) / max_length - 1e-9)));
  std::vector<double> cuts;
  for (int i = 0; i <= n; ++i) cuts.push_back(a + (b - a) * i / n);
  return cuts;
}
}  // namespace

bool SyntheticLocation::Has(Corridor corridor) const {
  switch (corridor) {
    case Corridor::kMiddleMain:
      return params_.num_main_lanes == 3;
    case Corridor::kExit:
      return params_.has_exit();
    default:
      return true;
  }
}

const Lane& SyntheticLocation::lane(Corridor corridor) const {
  const std::optional<Lane>& lane = lanes_.at(static_cast<std::size_t>(CorridorIndex(corridor)));
  if (!lane) {
    throw std::out_of_range("SyntheticLocation: no corridor " +
                            std::to_string(CorridorIndex(corridor)));
  }
  return *lane;
}

void SyntheticLocation::BuildMap() {
  const LocationParams& p = params_;
  const double w = p.lane_width;
  const bool three = p.num_main_lanes == 3;
  const bool exit = p.has_exit();
  // Station cuts of the mainline lanelets: every lanelet of one segment shares its bounds with
  // its neighbours, so all corridors are cut at the same stations.
  std::vector<double> cuts = Split(0.0, gore_nose_, 85.0);
  auto append = [&cuts](const std::vector<double>& more) {
    for (double c : more) {
      if (c > cuts.back() + 1e-9) cuts.push_back(c);
    }
  };
  cuts.push_back(p.accel_start);
  append(Split(p.accel_start, p.taper_start, 90.0));
  append(Split(p.taper_start, p.taper_end, 30.0));
  if (exit) {
    append(Split(p.taper_end, p.exit_start, 90.0));
    append(Split(p.exit_start, p.exit_start + p.exit_taper, 30.0));
    append(Split(p.exit_start + p.exit_taper, p.exit_diverge(), 90.0));
    append(Split(p.exit_diverge(), p.road_length, 90.0));
  } else {
    append(Split(p.taper_end, p.road_length, 90.0));
  }
  const std::size_t num_segments = cuts.size() - 1;

  // Lines as lateral offsets d(s); nodes at the cuts are shared between consecutive ways.
  enum Line { kLL, kLR, kR0, kSH, kACC, kLM, kEX, kNumLines };
  auto line_offset = [&](int line, double s) {
    switch (line) {
      case kLL: return p.num_main_lanes * w;
      case kLM: return 2.0 * w;
      case kLR: return w;
      case kR0: return 0.0;
      case kSH: return -p.shoulder_width;
      case kEX: return CentreOffset(Corridor::kExit, s) - 0.5 * Width(Corridor::kExit, s);
      default: return CentreOffset(Corridor::kMerge, s) - 0.5 * Width(Corridor::kMerge, s);
    }
  };
  std::map<std::pair<int, std::size_t>, std::int64_t> cut_nodes;  // (line, cut index) -> node
  std::function<std::int64_t(int, std::size_t)> cut_node = [&](int line, std::size_t cut) {
    // The taper ends in the node of the dashed line (width 0, no successor); the deceleration
    // lane starts in one.
    if (line == kACC && std::abs(cuts[cut] - p.taper_end) < 1e-9) return cut_node(kR0, cut);
    if (line == kEX && std::abs(cuts[cut] - p.exit_start) < 1e-9) return cut_node(kR0, cut);
    const auto key = std::make_pair(line, cut);
    auto it = cut_nodes.find(key);
    if (it != cut_nodes.end()) return it->second;
    const std::int64_t id = AddNode(ToGlobal(cuts[cut], line_offset(line, cuts[cut])));
    cut_nodes.emplace(key, id);
    return id;
  };
  auto line_way = [&](int line, std::size_t segment, const std::string& type,
                      const std::string& subtype) {
    const double a = cuts[segment], b = cuts[segment + 1];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a) / p.node_spacing - 1e-9)));
    std::vector<std::int64_t> ids{cut_node(line, segment)};
    for (int k = 1; k < n; ++k) {
      const double s = a + (b - a) * k / n;
      ids.push_back(AddNode(ToGlobal(s, line_offset(line, s))));
    }
    ids.push_back(cut_node(line, segment + 1));
    return AddWay(ids, type, subtype);
  };

  struct SegmentWays {
    std::int64_t ll = 0, lm = 0, lr = 0, r0 = 0, outer = 0;
  };
  std::vector<SegmentWays> seg(num_segments);
  auto in = [](double a, double b, double lo, double hi) {
    return a >= lo - 1e-9 && b <= hi + 1e-9;
  };
  const double shoulder_down_end = exit ? p.exit_start : p.road_length;
  for (std::size_t i = 0; i < num_segments; ++i) {
    const double a = cuts[i], b = cuts[i + 1];
    seg[i].ll = line_way(kLL, i, "line_thin", "solid");
    if (three) seg[i].lm = line_way(kLM, i, "line_thin", "dashed");
    seg[i].lr = line_way(kLR, i, "line_thin", "dashed");
    const bool merge_zone = in(a, b, p.accel_start, p.taper_end);
    const bool exit_zone = exit && in(a, b, p.exit_start, p.exit_diverge());
    seg[i].r0 = line_way(kR0, i, "line_thin", merge_zone || exit_zone ? "dashed" : "solid");
    if (in(a, b, 0.0, gore_nose_) || in(a, b, p.taper_end, shoulder_down_end)) {
      seg[i].outer = line_way(kSH, i, "road_border", "");
    } else if (merge_zone) {
      seg[i].outer = line_way(kACC, i, "line_thin", "solid");
    } else if (exit_zone) {
      seg[i].outer = line_way(kEX, i, "line_thin", "solid");
    }
  }
  auto cut_index = [&](double s) {
    std::size_t index = 0;
    for (std::size_t i = 0; i < cuts.size(); ++i) {
      if (std::abs(cuts[i] - s) < 1e-9) index = i;
    }
    return index;
  };
  // A ramp: centreline in station coordinates, bounds offset along the ramp's own normal, so its
  // true width is lane_width. The entry ramp's last nodes are the acceleration lane's first
  // nodes; the exit ramp's first nodes are the deceleration lane's last.
  auto ramp_bound_point = [&](Corridor corridor, double s, bool left) {
    const Vec2 centre = ToGlobal(s, CentreOffset(corridor, s));
    const double h = 1e-3;
    const Vec2 tangent = (ToGlobal(s + h, CentreOffset(corridor, s + h)) -
                          ToGlobal(s - h, CentreOffset(corridor, s - h)))
                             .normalized();
    const Vec2 normal(-tangent.y(), tangent.x());
    return Vec2(centre + (left ? 0.5 : -0.5) * w * normal);
  };
  struct RampWays {
    std::vector<double> cuts;
    std::vector<std::pair<std::int64_t, std::int64_t>> ways;  // (left, right) per lanelet
  };
  auto build_ramp = [&](Corridor corridor, double from, double to, std::int64_t first_left,
                        std::int64_t first_right, std::int64_t last_left,
                        std::int64_t last_right) {
    RampWays ramp;
    ramp.cuts = Split(from, to, 80.0);
    std::int64_t prev_left = 0, prev_right = 0;
    for (std::size_t j = 0; j + 1 < ramp.cuts.size(); ++j) {
      const double a = ramp.cuts[j], b = ramp.cuts[j + 1];
      const int n = std::max(1, static_cast<int>(std::ceil((b - a) / p.node_spacing - 1e-9)));
      std::vector<std::int64_t> left_ids, right_ids;
      for (int k = 0; k <= n; ++k) {
        const double s = a + (b - a) * k / n;
        const bool first = (j == 0 && k == 0);
        const bool last = (j + 2 == ramp.cuts.size() && k == n);
        if (k == 0 && j > 0) {
          left_ids.push_back(prev_left);
          right_ids.push_back(prev_right);
          continue;
        }
        if (first && first_left != 0) {
          left_ids.push_back(first_left);
          right_ids.push_back(first_right);
        } else if (last && last_left != 0) {
          left_ids.push_back(last_left);
          right_ids.push_back(last_right);
        } else {
          left_ids.push_back(AddNode(ramp_bound_point(corridor, s, true)));
          right_ids.push_back(AddNode(ramp_bound_point(corridor, s, false)));
        }
      }
      prev_left = left_ids.back();
      prev_right = right_ids.back();
      // Two statements, not two arguments: argument evaluation order is unspecified (g++ and
      // clang differ), and the way ids must not depend on the compiler. Right first, as the
      // committed dataset was written.
      const std::int64_t right_way = AddWay(right_ids, "line_thin", "solid");
      const std::int64_t left_way = AddWay(left_ids, "line_thin", "solid");
      ramp.ways.emplace_back(left_way, right_way);
    }
    return ramp;
  };
  // The shared nodes exist already (the lines' ways); one lookup per statement all the same.
  const std::size_t accel_cut = cut_index(p.accel_start);
  const std::int64_t accel_left = cut_node(kR0, accel_cut);
  const std::int64_t accel_right = cut_node(kACC, accel_cut);
  const RampWays entry = build_ramp(Corridor::kMerge, p.ramp_start, p.accel_start, 0, 0,
                                    accel_left, accel_right);
  RampWays exit_ramp;
  if (exit) {
    const std::size_t diverge_cut = cut_index(p.exit_diverge());
    const std::int64_t diverge_left = cut_node(kR0, diverge_cut);
    const std::int64_t diverge_right = cut_node(kEX, diverge_cut);
    exit_ramp = build_ramp(Corridor::kExit, p.exit_diverge(), p.exit_end(), diverge_left,
                           diverge_right, 0, 0);
  }

  // Lanelets.
  auto add_lanelet = [&](std::int64_t left, std::int64_t right, Corridor corridor,
                         std::string subtype, bool onramp, double a, double b,
                         bool offramp = false) {
    const std::int64_t id = 1000 + static_cast<std::int64_t>(lanelets_.size());
    lanelets_.push_back({id, left, right, corridor, std::move(subtype), onramp, a, b, offramp});
  };
  for (std::size_t i = 0; i < num_segments; ++i) {
    const double a = cuts[i], b = cuts[i + 1];
    if (three) {
      add_lanelet(seg[i].ll, seg[i].lm, Corridor::kLeftMain, "highway", false, a, b);
      add_lanelet(seg[i].lm, seg[i].lr, Corridor::kMiddleMain, "highway", false, a, b);
    } else {
      add_lanelet(seg[i].ll, seg[i].lr, Corridor::kLeftMain, "highway", false, a, b);
    }
    add_lanelet(seg[i].lr, seg[i].r0, Corridor::kRightMain, "highway", false, a, b);
    if (in(a, b, 0.0, gore_nose_)) {
      add_lanelet(seg[i].r0, seg[i].outer, Corridor::kShoulderUp, "emergency_lane", false, a, b);
    } else if (in(a, b, p.accel_start, p.taper_end)) {
      add_lanelet(seg[i].r0, seg[i].outer, Corridor::kMerge, "highway", true, a, b);
    } else if (in(a, b, p.taper_end, shoulder_down_end)) {
      add_lanelet(seg[i].r0, seg[i].outer, Corridor::kShoulderDown, "emergency_lane", false, a,
                  b);
    } else if (exit && in(a, b, p.exit_start, p.exit_diverge())) {
      add_lanelet(seg[i].r0, seg[i].outer, Corridor::kExit, "highway", false, a, b, true);
    }
  }
  for (std::size_t j = 0; j < entry.ways.size(); ++j) {
    add_lanelet(entry.ways[j].first, entry.ways[j].second, Corridor::kMerge, "highway", true,
                entry.cuts[j], entry.cuts[j + 1]);
  }
  for (std::size_t j = 0; j < exit_ramp.ways.size(); ++j) {
    add_lanelet(exit_ramp.ways[j].first, exit_ramp.ways[j].second, Corridor::kExit, "highway",
                false, exit_ramp.cuts[j], exit_ramp.cuts[j + 1], true);
  }

  // One merge::Lane per corridor from its lanelet chain (ordered by station). The lane index is
  // the corridor's number, as the paper location's five lanes always had.
  lanes_.assign(kNumCorridors, std::nullopt);
  for (int c = 0; c < kNumCorridors; ++c) {
    std::vector<const SynthLanelet*> chain;
    for (const SynthLanelet& l : lanelets_) {
      if (CorridorIndex(l.corridor) == c) chain.push_back(&l);
    }
    if (chain.empty()) continue;
    std::sort(chain.begin(), chain.end(),
              [](const SynthLanelet* x, const SynthLanelet* y) { return x->from_s < y->from_s; });
    std::vector<std::vector<Vec2>> left, right;
    std::vector<std::int64_t> ids;
    for (const SynthLanelet* l : chain) {
      left.push_back(BoundPoints(*l, true));
      right.push_back(BoundPoints(*l, false));
      ids.push_back(l->id);
    }
    lanes_[static_cast<std::size_t>(c)].emplace(c, std::move(left), std::move(right),
                                                std::move(ids));
  }
}

// ---- OSM ----------------------------------------------------------------------------------------

std::string Lanelet2OsmText(const SyntheticLocation& location) {
  const LocationParams& p = location.params();
  pugi::xml_document doc;
  pugi::xml_node decl = doc.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "UTF-8";
  pugi::xml_node osm = doc.append_child("osm");
  osm.append_attribute("version") = "0.6";
  osm.append_attribute("generator") = "merge-bench generate_synthetic_exid";
  auto add_tag = [](pugi::xml_node parent, const char* k, const std::string& v) {
    pugi::xml_node tag = parent.append_child("tag");
    tag.append_attribute("k") = k;
    tag.append_attribute("v") = v.c_str();
  };
  auto add_common = [](pugi::xml_node element, std::int64_t id) {
    element.append_attribute("id") = static_cast<long long>(id);
    element.append_attribute("visible") = "true";
    element.append_attribute("version") = "1";
  };
  for (const SynthNode& n : location.nodes()) {
    const auto [lat, lon] = LocalToLatLon(n.xy, p.utm_origin);
    pugi::xml_node node = osm.append_child("node");
    add_common(node, n.id);
    node.append_attribute("lat") = fmt::format("{:.11f}", lat).c_str();
    node.append_attribute("lon") = fmt::format("{:.11f}", lon).c_str();
    add_tag(node, "ele", "0");
  }
  for (const SynthWay& w : location.ways()) {
    pugi::xml_node way = osm.append_child("way");
    add_common(way, w.id);
    for (std::int64_t ref : w.node_ids) {
      way.append_child("nd").append_attribute("ref") = static_cast<long long>(ref);
    }
    add_tag(way, "type", w.type);
    if (!w.subtype.empty()) add_tag(way, "subtype", w.subtype);
  }
  const std::string speed = fmt::format("{:g}", p.speed_limit_kmh);
  for (const SynthLanelet& l : location.lanelets()) {
    pugi::xml_node rel = osm.append_child("relation");
    add_common(rel, l.id);
    for (const auto& [role, ref] : {std::pair<const char*, std::int64_t>{"left", l.left_way},
                                    std::pair<const char*, std::int64_t>{"right", l.right_way}}) {
      pugi::xml_node member = rel.append_child("member");
      member.append_attribute("type") = "way";
      member.append_attribute("role") = role;
      member.append_attribute("ref") = static_cast<long long>(ref);
    }
    add_tag(rel, "location", "nonurban");
    add_tag(rel, "one_way", "yes");
    add_tag(rel, "region", "de");
    add_tag(rel, "speed_limit", speed);
    add_tag(rel, "subtype", l.subtype);
    add_tag(rel, "type", "lanelet");
    if (l.onramp) add_tag(rel, "onramp", "yes");
    if (l.offramp) add_tag(rel, "offramp", "yes");
  }
  std::ostringstream out;
  doc.save(out, "  ", pugi::format_default, pugi::encoding_utf8);
  return out.str();
}

void WriteLanelet2Osm(const SyntheticLocation& location, const std::filesystem::path& path) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("WriteLanelet2Osm: cannot open " + path.string());
  out << Lanelet2OsmText(location);
  if (!out) throw std::runtime_error("WriteLanelet2Osm: cannot write " + path.string());
}

LoadedRoad LoadedRoadOf(const SyntheticLocation& location) {
  const LocationParams& p = location.params();
  Lanelet2Map map = ParseLanelet2Map(Lanelet2OsmText(location), p.location_name, p.utm_origin);
  Road road = BuildRoad(map);
  return LoadedRoad{std::move(map), std::move(road)};
}

std::filesystem::path MapPathIn(const std::filesystem::path& dataset_root,
                                const LocationParams& params) {
  return dataset_root / "maps" / "lanelet2" /
         (std::to_string(params.location_id) + "_" + params.location_name) /
         ("location" + std::to_string(params.location_id) + ".osm");
}


}  // namespace merge::synthetic
