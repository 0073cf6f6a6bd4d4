#include "scenarios/synthetic_exid.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <pugixml.hpp>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>

#include "models/collision.h"
#include "models/idm.h"
#include "models/mobil.h"
#include "scenarios/mining/merge_miner.h"
#include "scenarios/road_builder.h"
#include "scenarios/scenario.h"
#include "scenarios/yaml_fields.h"

namespace merge::synthetic {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Reference line samples: from kReferenceFrom (virtual straight upstream) every kReferenceStep.
constexpr double kReferenceFrom = -2000.0;
constexpr double kReferenceStep = 0.5;
constexpr double kReferenceAfterEnd = 600.0;

int CorridorIndex(Corridor c) { return static_cast<int>(c); }

}  // namespace

// ---- Sampling -------------------------------------------------------------------------------------

double Uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}

double Normal(std::mt19937_64& rng, double mean, double sd) {
  // Box-Muller; 1 - U keeps the logarithm's argument in (0, 1].
  const double u1 = 1.0 - Uniform01(rng);
  const double u2 = Uniform01(rng);
  return mean + sd * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

double ClampedNormal(std::mt19937_64& rng, double mean, double sd, double lo, double hi) {
  return std::clamp(Normal(rng, mean, sd), lo, hi);
}

double MinimumJerkBlend(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

namespace {
// d/du of MinimumJerkBlend.
double MinimumJerkBlendSlope(double u) {
  if (u <= 0.0 || u >= 1.0) return 0.0;
  return 30.0 * u * u * (1.0 - u) * (1.0 - u);
}
}  // namespace

// ---- Location geometry ----------------------------------------------------------------------------

double SyntheticLocation::ReferenceCurvature(double s) const {
  const LocationParams& p = params_;
  const double k = 1.0 / p.curve_radius;
  if (s <= p.curve_in || s >= p.curve_end) return 0.0;
  if (s < p.curve_full) return k * (s - p.curve_in) / (p.curve_full - p.curve_in);
  if (s <= p.curve_out) return k;
  return k * (p.curve_end - s) / (p.curve_end - p.curve_out);
}

double SyntheticLocation::ReferenceHeading(double s) const {
  // Integral of the piecewise linear curvature (clothoid - arc - clothoid).
  const LocationParams& p = params_;
  const double k = 1.0 / p.curve_radius;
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
      return 1.5 * w;
    case Corridor::kRightMain:
      return 0.5 * w;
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
        p.curve_radius > 0)) {
    throw std::invalid_argument("SyntheticLocation: inconsistent LocationParams");
  }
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

void SyntheticLocation::BuildMap() {
  const LocationParams& p = params_;
  const double w = p.lane_width;
  // Station cuts of the mainline lanelets: every lanelet of one segment shares its bounds with
  // its neighbours, so all corridors are cut at the same stations.
  std::vector<double> cuts = Split(0.0, gore_nose_, 85.0);
  cuts.push_back(p.accel_start);
  for (double c : Split(p.accel_start, p.taper_start, 90.0)) {
    if (c > p.accel_start) cuts.push_back(c);
  }
  for (double c : Split(p.taper_start, p.taper_end, 30.0)) {
    if (c > p.taper_start) cuts.push_back(c);
  }
  for (double c : Split(p.taper_end, p.road_length, 90.0)) {
    if (c > p.taper_end) cuts.push_back(c);
  }
  const std::size_t num_segments = cuts.size() - 1;

  // Lines as lateral offsets d(s); nodes at the cuts are shared between consecutive ways.
  enum Line { kLL, kLR, kR0, kSH, kACC, kNumLines };
  auto line_offset = [&](int line, double s) {
    switch (line) {
      case kLL: return 2.0 * w;
      case kLR: return w;
      case kR0: return 0.0;
      case kSH: return -p.shoulder_width;
      default: return CentreOffset(Corridor::kMerge, s) - 0.5 * Width(Corridor::kMerge, s);
    }
  };
  std::map<std::pair<int, std::size_t>, std::int64_t> cut_nodes;  // (line, cut index) -> node
  std::function<std::int64_t(int, std::size_t)> cut_node = [&](int line, std::size_t cut) {
    // The taper ends in the node of the dashed line (width 0, no successor).
    if (line == kACC && std::abs(cuts[cut] - p.taper_end) < 1e-9) return cut_node(kR0, cut);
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
    std::int64_t ll = 0, lr = 0, r0 = 0, outer = 0;
  };
  std::vector<SegmentWays> seg(num_segments);
  auto in = [](double a, double b, double lo, double hi) {
    return a >= lo - 1e-9 && b <= hi + 1e-9;
  };
  for (std::size_t i = 0; i < num_segments; ++i) {
    const double a = cuts[i], b = cuts[i + 1];
    seg[i].ll = line_way(kLL, i, "line_thin", "solid");
    seg[i].lr = line_way(kLR, i, "line_thin", "dashed");
    const bool merge_zone = in(a, b, p.accel_start, p.taper_end);
    seg[i].r0 = line_way(kR0, i, "line_thin", merge_zone ? "dashed" : "solid");
    if (in(a, b, 0.0, gore_nose_) || in(a, b, p.taper_end, p.road_length)) {
      seg[i].outer = line_way(kSH, i, "road_border", "");
    } else if (merge_zone) {
      seg[i].outer = line_way(kACC, i, "line_thin", "solid");
    }
  }
  // Ramp: centreline in station coordinates, bounds offset along the ramp's own normal, so its
  // true width is lane_width; its last nodes are the acceleration lane's first nodes.
  std::size_t accel_cut = 0;
  for (std::size_t i = 0; i < cuts.size(); ++i) {
    if (std::abs(cuts[i] - p.accel_start) < 1e-9) accel_cut = i;
  }
  const std::int64_t accel_left_node = cut_node(kR0, accel_cut);
  const std::int64_t accel_right_node = cut_node(kACC, accel_cut);
  auto ramp_bound_point = [&](double s, bool left) {
    const Vec2 centre = ToGlobal(s, CentreOffset(Corridor::kMerge, s));
    const double h = 1e-3;
    const Vec2 tangent = (ToGlobal(s + h, CentreOffset(Corridor::kMerge, s + h)) -
                          ToGlobal(s - h, CentreOffset(Corridor::kMerge, s - h)))
                             .normalized();
    const Vec2 normal(-tangent.y(), tangent.x());
    return Vec2(centre + (left ? 0.5 : -0.5) * w * normal);
  };
  const std::vector<double> ramp_cuts = Split(p.ramp_start, p.accel_start, 80.0);
  std::vector<std::pair<std::int64_t, std::int64_t>> ramp_ways;
  std::int64_t prev_left = 0, prev_right = 0;
  for (std::size_t j = 0; j + 1 < ramp_cuts.size(); ++j) {
    const double a = ramp_cuts[j], b = ramp_cuts[j + 1];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a) / p.node_spacing - 1e-9)));
    std::vector<std::int64_t> left_ids, right_ids;
    for (int k = 0; k <= n; ++k) {
      const double s = a + (b - a) * k / n;
      const bool last = (j + 2 == ramp_cuts.size() && k == n);
      if (k == 0 && j > 0) {
        left_ids.push_back(prev_left);
        right_ids.push_back(prev_right);
        continue;
      }
      left_ids.push_back(last ? accel_left_node : AddNode(ramp_bound_point(s, true)));
      right_ids.push_back(last ? accel_right_node : AddNode(ramp_bound_point(s, false)));
    }
    prev_left = left_ids.back();
    prev_right = right_ids.back();
    // Two statements, not two arguments: argument evaluation order is unspecified (g++ and clang
    // differ), and the way ids must not depend on the compiler. Right first, as the committed
    // dataset was written.
    const std::int64_t right_way = AddWay(right_ids, "line_thin", "solid");
    const std::int64_t left_way = AddWay(left_ids, "line_thin", "solid");
    ramp_ways.emplace_back(left_way, right_way);
  }

  // Lanelets.
  auto add_lanelet = [&](std::int64_t left, std::int64_t right, Corridor corridor,
                         std::string subtype, bool onramp, double a, double b) {
    const std::int64_t id = 1000 + static_cast<std::int64_t>(lanelets_.size());
    lanelets_.push_back({id, left, right, corridor, std::move(subtype), onramp, a, b});
  };
  for (std::size_t i = 0; i < num_segments; ++i) {
    const double a = cuts[i], b = cuts[i + 1];
    add_lanelet(seg[i].ll, seg[i].lr, Corridor::kLeftMain, "highway", false, a, b);
    add_lanelet(seg[i].lr, seg[i].r0, Corridor::kRightMain, "highway", false, a, b);
    if (in(a, b, 0.0, gore_nose_)) {
      add_lanelet(seg[i].r0, seg[i].outer, Corridor::kShoulderUp, "emergency_lane", false, a, b);
    } else if (in(a, b, p.accel_start, p.taper_end)) {
      add_lanelet(seg[i].r0, seg[i].outer, Corridor::kMerge, "highway", true, a, b);
    } else if (in(a, b, p.taper_end, p.road_length)) {
      add_lanelet(seg[i].r0, seg[i].outer, Corridor::kShoulderDown, "emergency_lane", false, a,
                  b);
    }
  }
  for (std::size_t j = 0; j < ramp_ways.size(); ++j) {
    add_lanelet(ramp_ways[j].first, ramp_ways[j].second, Corridor::kMerge, "highway", true,
                ramp_cuts[j], ramp_cuts[j + 1]);
  }

  // One merge::Lane per corridor from its lanelet chain (ordered by station).
  for (int c = 0; c < kNumCorridors; ++c) {
    std::vector<const SynthLanelet*> chain;
    for (const SynthLanelet& l : lanelets_) {
      if (CorridorIndex(l.corridor) == c) chain.push_back(&l);
    }
    std::sort(chain.begin(), chain.end(),
              [](const SynthLanelet* x, const SynthLanelet* y) { return x->from_s < y->from_s; });
    std::vector<std::vector<Vec2>> left, right;
    std::vector<std::int64_t> ids;
    for (const SynthLanelet* l : chain) {
      left.push_back(BoundPoints(*l, true));
      right.push_back(BoundPoints(*l, false));
      ids.push_back(l->id);
    }
    lanes_.emplace_back(c, std::move(left), std::move(right), std::move(ids));
  }
}

// ---- OSM ------------------------------------------------------------------------------------------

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

std::filesystem::path MapPathIn(const std::filesystem::path& dataset_root,
                                const LocationParams& params) {
  return dataset_root / "maps" / "lanelet2" /
         (std::to_string(params.location_id) + "_" + params.location_name) /
         ("location" + std::to_string(params.location_id) + ".osm");
}


// ---- Traffic simulation ---------------------------------------------------------------------------

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kSnapshotRing = 32;  // > max reaction delay / dt

unsigned Bit(Corridor c) { return 1u << CorridorIndex(c); }
constexpr Corridor kDriveCorridors[] = {Corridor::kLeftMain, Corridor::kRightMain,
                                        Corridor::kMerge};

/// One driver's parameters, drawn per vehicle.
struct Driver {
  IdmParams idm;
  MobilParams mobil;
  double reaction_delay = 0.5;  // [s]
  double noise_sd = 0.15;       // OU acceleration noise [m/s^2]
  double noise_tau = 2.5;       // its correlation time [s]
  double wander_sd = 0.1;       // lateral wander within the lane [m]
  double wander_tau = 5.0;      // [s]
  double lc_duration = 5.0;     // lateral profile of a lane change [s]
  double coop_decel = 1.5;      // deceleration accepted to let a signalling merger in [m/s^2]
};

Driver SampleCar(std::mt19937_64& rng) {
  Driver d;
  d.idm.v_des = ClampedNormal(rng, 33.0, 3.5, 26.0, 42.0);
  d.idm.tau = ClampedNormal(rng, 1.3, 0.25, 0.8, 2.0);
  d.idm.a_max = ClampedNormal(rng, 1.3, 0.3, 0.7, 2.0);
  d.idm.a_min = -ClampedNormal(rng, 2.0, 0.4, 1.2, 3.0);
  d.idm.d_min = Uniform(rng, 1.5, 3.0);
  d.idm.delta = 4.0;
  d.idm.clip_desired_gap = true;
  d.mobil.politeness = Uniform(rng, 0.0, 0.5);
  d.mobil.threshold = Uniform(rng, 0.1, 0.4);
  d.mobil.bias = Uniform(rng, 0.2, 0.4);
  d.mobil.b_safe = Uniform(rng, 2.0, 3.5);
  d.mobil.preferred_side = Side::kRight;
  d.reaction_delay = Uniform(rng, 0.3, 0.8);
  d.noise_sd = Uniform(rng, 0.08, 0.22);
  d.noise_tau = Uniform(rng, 1.5, 4.0);
  d.wander_sd = Uniform(rng, 0.05, 0.18);
  d.wander_tau = Uniform(rng, 3.0, 8.0);
  d.lc_duration = Uniform(rng, 4.0, 6.0);
  d.coop_decel = Uniform(rng, 0.5, 2.0);
  return d;
}

Driver SampleTruck(std::mt19937_64& rng) {
  Driver d = SampleCar(rng);
  d.idm.v_des = ClampedNormal(rng, 23.5, 0.8, 22.0, 25.5);
  d.idm.tau = ClampedNormal(rng, 1.8, 0.25, 1.3, 2.5);
  d.idm.a_max = ClampedNormal(rng, 0.6, 0.1, 0.4, 0.9);
  d.idm.a_min = -ClampedNormal(rng, 1.5, 0.2, 1.0, 2.0);
  d.idm.d_min = Uniform(rng, 2.5, 4.0);
  d.mobil.politeness = Uniform(rng, 0.2, 0.6);
  d.mobil.threshold = Uniform(rng, 0.8, 1.5);
  d.wander_sd = Uniform(rng, 0.03, 0.06);
  d.noise_sd = Uniform(rng, 0.05, 0.12);
  return d;
}

struct Truth {
  int frame = 0;
  double x = 0, y = 0, s = 0, d = 0, v = 0;
  Corridor lane = Corridor::kRightMain;
  bool in_lc = false;
  Corridor lc_from = Corridor::kRightMain, lc_to = Corridor::kRightMain;
  bool visible = false;  // inside the recorded area (else logged only as smoothing margin)
};

struct Agent {
  int uid = 0;
  bool truck = false, merger = false, key = false;
  double length = 4.5, width = 1.9;
  Driver drv;
  double s = 0, v = 0, a = 0;
  double s_prev = 0, d_prev = 0;
  Corridor lane = Corridor::kRightMain;
  bool in_lc = false;
  Corridor lc_from = Corridor::kRightMain, lc_to = Corridor::kRightMain;
  double lc_t0 = 0, lc_T = 0, lc_off0 = 0;
  double wander = 0, noise = 0, d = 0, yaw = 0;
  double last_lc_end = -1e9, next_mobil = 0;
  bool indicator = false;
  bool alive = true;
  std::vector<Truth> log;
};

struct Snap {
  int agent = 0;
  double s = 0, v = 0, d = 0, length = 0;
  unsigned occ = 0;
};

struct Snapshot {
  std::vector<Snap> snaps;       // sorted by s
  std::vector<int> pos_of_agent; // agent uid -> index in snaps, -1 if absent
  int Pos(int uid) const {
    return uid < static_cast<int>(pos_of_agent.size()) ? pos_of_agent[uid] : -1;
  }
};

struct Neighbour {
  int pos = -1;  // index into the snapshot
  double gap = kInf;
  double v = 0.0;
};

/// A vehicle placed by the scenario design: its lane, its centre station relative to the merger
/// when the merger reaches the acceleration lane, its speed then.
struct KeySpec {
  Corridor lane = Corridor::kRightMain;
  double rel = 0.0;
  double v = 24.0;
  bool truck = false;
  double v_des = 0.0;      // <= 0: v
  double tau = 0.0;        // <= 0: drawn
  double threshold = 1.5;  // MOBIL threshold (reluctant to leave the lane)
  bool equilibrium = false;  // v_des from the IDM equilibrium with the key vehicle ahead
};

struct Design {
  double merger_speed = 18.0;
  double merger_accel = 0.5;      // after the acceleration lane starts [m/s^2]
  double merger_speed_cap = 25.0;
  double lc_earliest = 0.4;       // after arrival [s]
  double lc_duration = 4.2;       // [s]
  double crossing_min = 0.0, crossing_max = 4.0;  // boundary crossing after arrival [s]
  double flow_left = 700.0, flow_right = 450.0;   // background [veh/h]
  double left_speed = 33.0;
  double truck_share = 0.3;
  std::vector<KeySpec> keys;
  int min_target_vehicles = 3, max_target_vehicles = 3;
  int passing_key = -1;           // index into keys of the vehicle that must pass first
};

Design DesignFor(ScenarioKind kind) {
  Design d;
  switch (kind) {
    case ScenarioKind::kEarlyMerge:
      d.merger_speed = 18.0;
      d.merger_accel = 0.5;
      d.merger_speed_cap = 25.0;
      d.lc_earliest = 0.4;
      d.lc_duration = 4.2;
      d.crossing_min = 0.0;
      d.crossing_max = 4.0;
      d.flow_left = 600.0;
      d.flow_right = 450.0;
      d.keys = {{Corridor::kRightMain, 100.0, 23.0, true, 23.0, 0.0, 3.0, false},
                {Corridor::kRightMain, 52.0, 23.0, false, 0.0, 0.0, 1.5, true},
                {Corridor::kRightMain, -90.0, 24.0, false, 24.5, 1.3, 1.5, false}};
      d.min_target_vehicles = 3;
      d.max_target_vehicles = 3;
      break;
    case ScenarioKind::kDenseMerge:
      d.merger_speed = 22.0;
      d.merger_accel = 0.3;
      d.merger_speed_cap = 24.5;
      d.lc_earliest = 5.0;
      d.lc_duration = 5.0;
      d.crossing_min = 6.5;
      d.crossing_max = 9.5;
      d.flow_left = 1300.0;
      d.flow_right = 800.0;
      d.left_speed = 31.0;
      d.keys = {{Corridor::kRightMain, 150.0, 23.5, true, 23.5, 0.0, 3.0, false},
                {Corridor::kRightMain, 110.0, 23.5, false, 0.0, 0.0, 1.6, true},
                {Corridor::kRightMain, 68.0, 23.5, false, 0.0, 0.0, 1.6, true},
                {Corridor::kRightMain, 20.5, 23.5, false, 0.0, 0.0, 1.6, true},
                {Corridor::kRightMain, -34.5, 23.5, false, 0.0, 0.0, 1.6, true},
                {Corridor::kRightMain, -75.0, 23.5, false, 0.0, 0.0, 1.6, true},
                {Corridor::kRightMain, -115.0, 23.5, true, 0.0, 0.0, 3.0, true}};
      d.min_target_vehicles = 5;
      d.max_target_vehicles = 100;
      break;
    case ScenarioKind::kLetPass:
      d.merger_speed = 20.5;
      d.merger_accel = 0.0;
      d.merger_speed_cap = 20.5;
      d.lc_earliest = 3.0;
      d.lc_duration = 4.4;
      d.crossing_min = 6.0;
      d.crossing_max = 9.5;
      d.flow_left = 1000.0;
      d.flow_right = 500.0;
      d.keys = {{Corridor::kRightMain, 190.0, 25.0, false, 25.2, 1.4, 1.5, false},
                {Corridor::kRightMain, -24.0, 26.0, false, 26.3, 1.2, 100.0, false},
                {Corridor::kRightMain, -125.0, 24.5, false, 25.0, 1.5, 1.5, false}};
      d.passing_key = 1;
      d.min_target_vehicles = 2;
      d.max_target_vehicles = 100;
      break;
  }
  return d;
}

class TrafficSim {
 public:
  TrafficSim(const SyntheticLocation& location, const SyntheticScenario& spec,
             const GeneratorParams& params, std::mt19937_64& rng)
      : loc_(location), spec_(spec), params_(params), rng_(rng), design_(DesignFor(spec.kind)) {
    dt_ = 1.0 / params_.frame_rate;
    num_frames_ = static_cast<int>(std::llround(params_.duration * params_.frame_rate));
    ring_.resize(kSnapshotRing);
  }

  bool Run(std::string* why);

  std::vector<Agent>& agents() { return agents_; }
  const std::vector<LaneChangeRecord>& lane_changes() const { return lane_changes_; }
  int merger_uid() const { return merger_uid_; }
  int arrival_frame() const { return arrival_frame_; }
  double min_separation() const { return min_separation_; }
  const ScenarioSummary& summary() const { return summary_; }
  std::vector<int>& lc_agent() { return lc_agent_; }

 private:
  double Time(long step) const { return t0_ + static_cast<double>(step) * dt_; }
  double Metric(const Agent& a) const {
    return 1.0 - loc_.ReferenceCurvature(a.s) * a.d;
  }
  unsigned Occupancy(const Agent& a) const;
  unsigned Attention(const Agent& a) const {
    unsigned m = Bit(a.lane);
    if (a.in_lc) m |= Bit(a.lc_from) | Bit(a.lc_to);
    return m;
  }
  void BuildSnapshot(Snapshot* snap) const;
  Neighbour Ahead(const Snapshot& snap, int pos, unsigned mask) const;
  Neighbour Behind(const Snapshot& snap, int pos, unsigned mask) const;
  double Idm(const Agent& a, double v, const Neighbour& lead) const {
    return IdmAcceleration(v, lead.v, lead.pos < 0 ? kIdmFreeRoadGap : lead.gap, a.drv.idm);
  }
  double CarFollowing(const Agent& a, const Snapshot& snap) const;
  void Spawn(double t);
  bool TrySpawn(Corridor lane, const Driver& drv, bool truck, double v, double t, bool key,
                bool merger, double s_at);
  void MobilDecisions(const Snapshot& snap, double t);
  bool MergerLogic(const Snapshot& snap, double t, std::string* why);
  void Integrate(Agent& a, double t);
  void CheckCollisions(double t);
  void StartLaneChange(Agent& a, Corridor to, double duration, double t);
  double MergerScriptAccel(const Agent& a, double t) const;

  const SyntheticLocation& loc_;
  const SyntheticScenario& spec_;
  const GeneratorParams& params_;
  std::mt19937_64& rng_;
  Design design_;
  double dt_ = 0.04;
  int num_frames_ = 0;
  double t0_ = 0.0;
  long step_ = 0;
  std::vector<Agent> agents_;
  std::vector<Snapshot> ring_;
  std::vector<LaneChangeRecord> lane_changes_;
  std::vector<int> lc_agent_;  // uid per lane_changes_ entry
  // Spawning.
  double next_arrival_[2] = {0, 0};
  bool pending_valid_[2] = {false, false};
  Driver pending_driver_[2];
  bool pending_truck_[2] = {false, false};
  double block_from_ = kInf, block_to_ = -kInf;  // right-lane background blocked
  std::vector<double> key_spawn_time_;
  std::vector<bool> key_spawned_;
  std::vector<int> key_uid_;
  double merger_spawn_time_ = 0.0, merger_spawn_s_ = 0.0;
  bool merger_spawned_ = false;
  int merger_uid_ = -1;
  int arrival_frame_ = -1;
  double arrival_time_ = kInf;
  bool merger_lc_started_ = false;
  double min_separation_ = kInf;
  ScenarioSummary summary_;
};

unsigned TrafficSim::Occupancy(const Agent& a) const {
  unsigned occ = 0;
  const double rel_yaw = a.yaw - loc_.ReferenceHeading(a.s);
  const double half = 0.5 * a.width + 0.5 * a.length * std::abs(std::sin(rel_yaw));
  for (Corridor c : kDriveCorridors) {
    if (a.s < loc_.SimBegin(c) || a.s > loc_.SimEnd(c)) continue;
    const double w = loc_.Width(c, a.s);
    if (w < 0.05) continue;
    const double centre = loc_.CentreOffset(c, a.s);
    const double overlap =
        std::min(centre + 0.5 * w, a.d + half) - std::max(centre - 0.5 * w, a.d - half);
    if (overlap > 0.1) occ |= Bit(c);
  }
  if (a.in_lc) occ |= Bit(a.lc_from) | Bit(a.lc_to);
  return occ;
}

void TrafficSim::BuildSnapshot(Snapshot* snap) const {
  snap->snaps.clear();
  for (const Agent& a : agents_) {
    if (!a.alive) continue;
    snap->snaps.push_back({a.uid, a.s, a.v, a.d, a.length, Occupancy(a)});
  }
  std::sort(snap->snaps.begin(), snap->snaps.end(), [](const Snap& x, const Snap& y) {
    return x.s != y.s ? x.s < y.s : x.agent < y.agent;
  });
  snap->pos_of_agent.assign(agents_.size(), -1);
  for (std::size_t i = 0; i < snap->snaps.size(); ++i) {
    snap->pos_of_agent[snap->snaps[i].agent] = static_cast<int>(i);
  }
}

Neighbour TrafficSim::Ahead(const Snapshot& snap, int pos, unsigned mask) const {
  const Snap& self = snap.snaps[pos];
  const double g = 1.0 - loc_.ReferenceCurvature(self.s) * self.d;
  for (std::size_t k = pos + 1; k < snap.snaps.size(); ++k) {
    const Snap& o = snap.snaps[k];
    if (o.s - self.s > 400.0) break;
    if ((o.occ & mask) == 0) continue;
    return {static_cast<int>(k), (o.s - self.s) * g - 0.5 * (o.length + self.length), o.v};
  }
  return {};
}

Neighbour TrafficSim::Behind(const Snapshot& snap, int pos, unsigned mask) const {
  const Snap& self = snap.snaps[pos];
  const double g = 1.0 - loc_.ReferenceCurvature(self.s) * self.d;
  for (int k = pos - 1; k >= 0; --k) {
    const Snap& o = snap.snaps[k];
    if (self.s - o.s > 400.0) break;
    if ((o.occ & mask) == 0) continue;
    return {k, (self.s - o.s) * g - 0.5 * (o.length + self.length), o.v};
  }
  return {};
}

double TrafficSim::CarFollowing(const Agent& a, const Snapshot& snap) const {
  const int pos = snap.Pos(a.uid);
  if (pos < 0) return 0.0;
  const Snap& self = snap.snaps[pos];
  double acc = IdmAcceleration(self.v, self.v, kIdmFreeRoadGap, a.drv.idm);
  const unsigned attention = Attention(a);
  for (Corridor c : kDriveCorridors) {
    if ((attention & Bit(c)) == 0) continue;
    const Neighbour lead = Ahead(snap, pos, Bit(c));
    if (lead.pos >= 0) acc = std::min(acc, Idm(a, self.v, lead));
  }
  // Cooperative yielding: a right-lane driver lets a signalling merger in ahead of it if that
  // costs at most its coop_decel.
  if (a.lane == Corridor::kRightMain && !a.in_lc && merger_uid_ >= 0 && !a.merger) {
    const Agent& m = agents_[merger_uid_];
    const int mp = snap.Pos(m.uid);
    if (m.alive && m.indicator && !m.in_lc && m.lane == Corridor::kMerge && mp >= 0) {
      const Snap& ms = snap.snaps[mp];
      const double gap = (ms.s - self.s) - 0.5 * (ms.length + self.length);
      if (gap > 0.0 && gap < 150.0) {
        const double a_coop = IdmAcceleration(self.v, ms.v, gap, a.drv.idm);
        if (a_coop >= -a.drv.coop_decel) acc = std::min(acc, a_coop);
      }
    }
  }
  return acc;
}

double TrafficSim::MergerScriptAccel(const Agent& a, double t) const {
  // The human holds its ramp speed (a proportional speed keeper), then accelerates as the
  // scenario prescribes up to a cruising speed.
  constexpr double kGain = 0.5;  // [1/s]
  if (t < arrival_time_) return kGain * (design_.merger_speed - a.v);
  if (design_.merger_accel > 0.0 && a.v < design_.merger_speed_cap) return design_.merger_accel;
  const double target = design_.merger_accel > 0.0 ? design_.merger_speed_cap
                                                  : design_.merger_speed;
  return kGain * (target - a.v);
}

bool TrafficSim::TrySpawn(Corridor lane, const Driver& drv, bool truck, double v, double t,
                          bool key, bool merger, double s_at) {
  // Nearest vehicle ahead in the lane at the spawn point; the gap is taken conservatively with
  // the longest possible new vehicle (12.5 m), whose size is drawn only once it fits.
  double gap = kInf, v_lead = v;
  for (const Agent& o : agents_) {
    if (!o.alive || (Occupancy(o) & Bit(lane)) == 0) continue;
    const double ds = o.s - s_at;
    if (ds < -20.0) continue;
    const double g = ds - 0.5 * (o.length + 12.5);
    if (g < gap) {
      gap = g;
      v_lead = o.v;
    }
  }
  double v0 = v;
  if (gap < 250.0) v0 = std::min(v0, v_lead + 1.0);
  if (gap < drv.idm.d_min + v0 * drv.idm.tau + 5.0) return false;
  Agent a;
  a.uid = static_cast<int>(agents_.size());
  a.truck = truck;
  a.key = key;
  a.merger = merger;
  a.drv = drv;
  if (truck) {
    a.length = ClampedNormal(rng_, 10.6, 0.8, 9.0, 12.5);
    a.width = ClampedNormal(rng_, 3.2, 0.06, 3.05, 3.35);
  } else {
    a.length = ClampedNormal(rng_, 4.6, 0.3, 3.9, 5.3);
    a.width = ClampedNormal(rng_, 1.95, 0.08, 1.75, 2.15);
  }
  a.s = s_at;
  a.v = v0;
  a.lane = lane;
  a.d = loc_.CentreOffset(lane, s_at);
  a.s_prev = a.s - v0 * dt_;
  a.d_prev = loc_.CentreOffset(lane, a.s_prev);
  a.yaw = loc_.ReferenceHeading(s_at) + std::atan(loc_.CentreSlope(lane, s_at));
  a.next_mobil = t + Uniform(rng_, 1.0, 3.0);
  a.noise = Normal(rng_, 0.0, drv.noise_sd);
  agents_.push_back(a);
  return true;
}

void TrafficSim::Spawn(double t) {
  const double s_spawn = loc_.SimBegin(Corridor::kLeftMain);
  // Background inflow on both main lanes.
  for (int lane_index = 0; lane_index < 2; ++lane_index) {
    const Corridor lane = lane_index == 0 ? Corridor::kLeftMain : Corridor::kRightMain;
    if (t < next_arrival_[lane_index]) continue;
    if (lane == Corridor::kRightMain && t >= block_from_ && t <= block_to_) {
      next_arrival_[lane_index] = block_to_;
      continue;
    }
    if (!pending_valid_[lane_index]) {
      const bool truck = lane == Corridor::kRightMain && Uniform01(rng_) < design_.truck_share;
      pending_truck_[lane_index] = truck;
      pending_driver_[lane_index] = truck ? SampleTruck(rng_) : SampleCar(rng_);
      if (lane == Corridor::kLeftMain) {
        pending_driver_[lane_index].idm.v_des =
            ClampedNormal(rng_, design_.left_speed + 1.0, 3.0, 27.0, 42.0);
      }
      pending_valid_[lane_index] = true;
    }
    const Driver& drv = pending_driver_[lane_index];
    if (TrySpawn(lane, drv, pending_truck_[lane_index], drv.idm.v_des, t, false, false,
                 s_spawn)) {
      pending_valid_[lane_index] = false;
      const double flow = lane == Corridor::kLeftMain ? design_.flow_left : design_.flow_right;
      const double mean = 3600.0 / flow;
      const double h_min = 0.9;
      next_arrival_[lane_index] =
          t + h_min - (mean - h_min) * std::log(1.0 - Uniform01(rng_));
    }
  }
  // Key vehicles.
  for (std::size_t k = 0; k < design_.keys.size(); ++k) {
    if (key_spawned_[k] || t < key_spawn_time_[k]) continue;
    const KeySpec& ks = design_.keys[k];
    Driver drv = ks.truck ? SampleTruck(rng_) : SampleCar(rng_);
    drv.idm.v_des = ks.v_des > 0 ? ks.v_des : ks.v;
    if (ks.tau > 0) drv.idm.tau = ks.tau;
    drv.mobil.threshold = ks.threshold;
    if (ks.equilibrium && k > 0) {
      // IDM equilibrium behind the previous key vehicle at the design spacing:
      // s_e = d*(v, v) / sqrt(1 - (v / v_des)^4) solved for v_des with d* = 0.85 s_e.
      const double spacing = design_.keys[k - 1].rel - ks.rel;
      const double bumper = spacing - 0.5 * ((design_.keys[k - 1].truck ? 10.6 : 4.6) +
                                             (ks.truck ? 10.6 : 4.6));
      const double target = 0.85 * bumper;
      drv.idm.tau = std::clamp((target - drv.idm.d_min) / ks.v, 0.8, 2.2);
      const double d_star = drv.idm.d_min + ks.v * drv.idm.tau;
      const double ratio = std::min(0.95, d_star / bumper);
      drv.idm.v_des = ks.v / std::pow(1.0 - ratio * ratio, 0.25);
      if (ks.truck) drv.idm.v_des = std::min(drv.idm.v_des, 25.5);
    }
    if (TrySpawn(ks.lane, drv, ks.truck, ks.v, t, true, false, s_spawn)) {
      key_spawned_[k] = true;
      key_uid_[k] = agents_.back().uid;
    }
  }
  // The merging human on the ramp.
  if (!merger_spawned_ && t >= merger_spawn_time_) {
    Driver drv = SampleCar(rng_);
    drv.idm.v_des = 33.0;
    drv.idm.tau = 1.2;
    drv.idm.a_max = 1.5;
    drv.idm.a_min = -2.5;
    drv.idm.d_min = 2.0;
    drv.noise_sd = 0.04;
    drv.wander_sd = 0.08;
    drv.lc_duration = design_.lc_duration;
    if (TrySpawn(Corridor::kMerge, drv, false, design_.merger_speed, t, true, true,
                 merger_spawn_s_)) {
      merger_spawned_ = true;
      merger_uid_ = agents_.back().uid;
    }
  }
}

void TrafficSim::StartLaneChange(Agent& a, Corridor to, double duration, double t) {
  a.in_lc = true;
  a.lc_from = a.lane;
  a.lc_to = to;
  a.lc_t0 = t;
  a.lc_T = duration;
  a.lc_off0 = a.wander;
  LaneChangeRecord record;
  record.from = a.lane;
  record.to = to;
  record.start_time = t;
  record.duration = duration;
  record.merger = a.merger;
  lane_changes_.push_back(record);
  lc_agent_.push_back(a.uid);
}

void TrafficSim::MobilDecisions(const Snapshot& snap, double t) {
  for (Agent& a : agents_) {
    if (!a.alive || a.merger || a.in_lc || t < a.next_mobil) continue;
    a.next_mobil = t + 1.0;
    if (a.lane != Corridor::kLeftMain && a.lane != Corridor::kRightMain) continue;
    if (t - a.last_lc_end < 4.0 || a.s < -900.0 || a.s > loc_.params().road_length - 80.0) continue;
    const int pos = snap.Pos(a.uid);
    if (pos < 0) continue;
    const Snap& self = snap.snaps[pos];
    const Corridor target =
        a.lane == Corridor::kLeftMain ? Corridor::kRightMain : Corridor::kLeftMain;
    const Side side = a.lane == Corridor::kLeftMain ? Side::kRight : Side::kLeft;
    const Neighbour lead = Ahead(snap, pos, Bit(a.lane));
    const Neighbour old_follower = Behind(snap, pos, Bit(a.lane));
    const Neighbour new_lead = Ahead(snap, pos, Bit(target));
    const Neighbour new_follower = Behind(snap, pos, Bit(target));
    if ((new_lead.pos >= 0 && new_lead.gap < 2.0) ||
        (new_follower.pos >= 0 && new_follower.gap < 2.0)) {
      continue;
    }
    MobilAccelerations acc;
    acc.self_now = Idm(a, self.v, lead);
    // Anticipation: a right-lane driver counts a merger on the acceleration lane ahead as a
    // leader it will soon have (the incentive to make room by moving left).
    if (a.lane == Corridor::kRightMain && merger_uid_ >= 0) {
      const Agent& m = agents_[merger_uid_];
      const int mp = snap.Pos(m.uid);
      if (m.alive && m.lane == Corridor::kMerge && !m.in_lc && mp >= 0 &&
          m.s > loc_.params().accel_start - 60.0) {
        const Snap& ms = snap.snaps[mp];
        const double gap = ms.s - self.s - 0.5 * (ms.length + self.length);
        if (gap > 0.0 && gap < 150.0) {
          acc.self_now = std::min(acc.self_now, IdmAcceleration(self.v, ms.v, gap, a.drv.idm));
        }
      }
    }
    acc.self_after = Idm(a, self.v, new_lead);
    if (new_follower.pos >= 0) {
      const Agent& f = agents_[snap.snaps[new_follower.pos].agent];
      const double vf = snap.snaps[new_follower.pos].v;
      Neighbour f_lead = new_lead;
      if (f_lead.pos >= 0) f_lead.gap = new_lead.gap + new_follower.gap + self.length;
      acc.new_follower_now = Idm(f, vf, f_lead);
      acc.new_follower_after = IdmAcceleration(vf, self.v, new_follower.gap, f.drv.idm);
    }
    if (old_follower.pos >= 0) {
      const Agent& o = agents_[snap.snaps[old_follower.pos].agent];
      const double vo = snap.snaps[old_follower.pos].v;
      acc.old_follower_now = IdmAcceleration(vo, self.v, old_follower.gap, o.drv.idm);
      Neighbour o_lead = lead;
      if (o_lead.pos >= 0) o_lead.gap = lead.gap + old_follower.gap + self.length;
      acc.old_follower_after = Idm(o, vo, o_lead);
    }
    const MobilDecision decision = EvaluateMobil(acc, side, a.drv.mobil);
    if (decision.change) StartLaneChange(a, target, a.drv.lc_duration, t);
  }
}

bool TrafficSim::MergerLogic(const Snapshot& snap, double t, std::string* why) {
  if (merger_uid_ < 0) return true;
  Agent& m = agents_[merger_uid_];
  if (!m.alive) return true;
  if (arrival_frame_ < 0 && m.s >= loc_.params().accel_start) {
    arrival_time_ = t;
    arrival_frame_ = static_cast<int>(std::llround(t / dt_));
  }
  if (arrival_frame_ < 0 || merger_lc_started_) return true;
  const double earliest = arrival_time_ + design_.lc_earliest;
  // The indicator goes on 1.5 s before the earliest change; a merger letting a vehicle pass
  // first signals only once that vehicle is ahead (it does not claim the gap in front of it).
  bool passed = true;
  if (design_.passing_key >= 0) {
    const int uid = key_uid_[design_.passing_key];
    passed = uid >= 0 && agents_[uid].alive && agents_[uid].s > m.s;
  }
  if (t >= earliest - 1.5 && passed) m.indicator = true;
  if (t < earliest) return true;
  const int pos = snap.Pos(m.uid);
  if (pos < 0) return true;
  const double T = design_.lc_duration;
  const Neighbour lead = Ahead(snap, pos, Bit(Corridor::kRightMain));
  const Neighbour follower = Behind(snap, pos, Bit(Corridor::kRightMain));
  if (m.s + m.v * T + 0.5 * design_.merger_accel * T * T > loc_.params().taper_start - 5.0) {
    *why = fmt::format(
        "the merger found no acceptable gap before the taper (last check: leader {} gap {:.1f} m "
        "at {:.1f} m/s, follower {} gap {:.1f} m at {:.1f} m/s, merger {:.1f} m/s)",
        lead.pos >= 0 ? snap.snaps[lead.pos].agent : -1, lead.gap, lead.v,
        follower.pos >= 0 ? snap.snaps[follower.pos].agent : -1, follower.gap, follower.v, m.v);
    if (design_.passing_key >= 0) *why += fmt::format(" passing key uid {}", key_uid_[design_.passing_key]);
    return false;
  }
  bool ok = true;
  if (lead.pos >= 0) {
    ok = ok && lead.gap >= 4.0 &&
         lead.gap + (lead.v - m.v) * 0.5 * T >= std::max(8.0, 0.4 * m.v);
  }
  if (follower.pos >= 0) {
    IdmParams generic;
    generic.a_max = 1.2;
    generic.a_min = -2.0;
    generic.tau = 1.2;
    generic.d_min = 2.0;
    generic.v_des = 33.0;
    generic.clip_desired_gap = true;
    ok = ok && follower.gap >= std::max(8.0, 0.5 * follower.v) &&
         IdmAcceleration(follower.v, m.v, follower.gap, generic) >= -2.0;
  }
  if (design_.passing_key >= 0) {
    const int uid = key_uid_[design_.passing_key];
    const int kp = uid >= 0 ? snap.Pos(uid) : -1;
    ok = ok && kp >= 0 && lead.pos == kp;
  }
  if (!ok) return true;
  merger_lc_started_ = true;
  StartLaneChange(m, Corridor::kRightMain, T, t);
  summary_.lane_change_start_time = t - arrival_time_;
  summary_.lane_change_duration = T;
  summary_.front_gap_at_start = lead.pos >= 0 ? lead.gap : kInf;
  summary_.rear_gap_at_start = follower.pos >= 0 ? follower.gap : kInf;
  summary_.lead_speed_at_start = lead.pos >= 0 ? lead.v : 0.0;
  summary_.follower_speed_at_start = follower.pos >= 0 ? follower.v : 0.0;
  return true;
}

void TrafficSim::Integrate(Agent& a, double t) {
  const double v_new = std::max(0.0, a.v + a.a * dt_);
  const double travelled = a.v + a.a * dt_ < 0.0 && a.a < 0.0
                               ? a.v * a.v / (2.0 * -a.a)
                               : 0.5 * (a.v + v_new) * dt_;
  double slope = 0.0;
  if (a.in_lc) {
    const double w = MinimumJerkBlend((t - a.lc_t0) / a.lc_T);
    slope = (1 - w) * loc_.CentreSlope(a.lc_from, a.s) + w * loc_.CentreSlope(a.lc_to, a.s);
  } else {
    slope = loc_.CentreSlope(a.lane, a.s);
  }
  const double g = std::hypot(1.0 - loc_.ReferenceCurvature(a.s) * a.d, slope);
  a.s_prev = a.s;
  a.d_prev = a.d;
  a.s += travelled / g;
  a.v = v_new;
  const double t_new = t + dt_;
  if (a.in_lc) {
    const double u = (t_new - a.lc_t0) / a.lc_T;
    const double w = MinimumJerkBlend(u);
    a.d = (1 - w) * (loc_.CentreOffset(a.lc_from, a.s) + a.lc_off0) +
          w * loc_.CentreOffset(a.lc_to, a.s);
    if (u >= 1.0) {
      a.in_lc = false;
      a.lane = a.lc_to;
      a.wander = 0.0;
      a.last_lc_end = t_new;
      a.indicator = false;
    }
  } else {
    const double w = loc_.Width(a.lane, a.s);
    const double max_wander = std::max(0.0, 0.5 * (w - a.width) - 0.2);
    a.wander += -a.wander / a.drv.wander_tau * dt_ +
                a.drv.wander_sd * std::sqrt(2.0 * dt_ / a.drv.wander_tau) * Normal(rng_, 0, 1);
    a.wander = std::clamp(a.wander, -max_wander, max_wander);
    a.d = loc_.CentreOffset(a.lane, a.s) + a.wander;
  }
  const double ds = a.s - a.s_prev;
  const double along = ds * (1.0 - loc_.ReferenceCurvature(a.s) * a.d);
  if (along > 1e-6) a.yaw = loc_.ReferenceHeading(a.s) + std::atan2(a.d - a.d_prev, along);
  a.noise += -a.noise / a.drv.noise_tau * dt_ +
             a.drv.noise_sd * std::sqrt(2.0 * dt_ / a.drv.noise_tau) * Normal(rng_, 0, 1);
  if (a.s > loc_.SimEnd(a.lane) && !a.in_lc) a.alive = false;
}

void TrafficSim::CheckCollisions(double t) {
  std::vector<int> order;
  for (const Agent& a : agents_) {
    if (a.alive) order.push_back(a.uid);
  }
  std::sort(order.begin(), order.end(),
            [&](int x, int y) { return agents_[x].s < agents_[y].s; });
  auto box = [&](const Agent& a) {
    return OrientedBox{loc_.ToGlobal(a.s, a.d), a.yaw, a.length, a.width};
  };
  for (std::size_t i = 0; i < order.size(); ++i) {
    const Agent& a = agents_[order[i]];
    const OrientedBox ba = box(a);
    for (std::size_t j = i + 1; j < order.size(); ++j) {
      const Agent& b = agents_[order[j]];
      if (b.s - a.s > 25.0) break;
      const OrientedBox bb = box(b);
      const double sep = BoxSeparation(ba, bb);
      if (std::abs(a.d - b.d) < 0.5 * (a.width + b.width) + 1.0) {
        min_separation_ = std::min(min_separation_, sep);
      }
      if (BoxesOverlap(ba, bb)) {
        throw GenerationError(fmt::format(
            "synthetic recording {}: vehicles {} and {} overlap at t = {:.2f} s (stations "
            "{:.2f} / {:.2f} m, offsets {:.2f} / {:.2f} m)",
            spec_.recording_id, a.uid, b.uid, t, a.s, b.s, a.d, b.d));
      }
    }
  }
}

bool TrafficSim::Run(std::string* why) {
  const LocationParams& lp = loc_.params();
  t0_ = -params_.warmup;
  const double t_a = params_.merger_arrival;
  // Key vehicles enter at the upstream end at the time that puts them at their design station
  // when the merger reaches the acceleration lane.
  const double s_spawn = loc_.SimBegin(Corridor::kLeftMain);
  key_spawn_time_.clear();
  for (const KeySpec& k : design_.keys) {
    key_spawn_time_.push_back(t_a - (lp.accel_start + k.rel - s_spawn) / k.v);
  }
  key_spawned_.assign(design_.keys.size(), false);
  key_uid_.assign(design_.keys.size(), -1);
  for (std::size_t k = 0; k < design_.keys.size(); ++k) {
    if (design_.keys[k].lane == Corridor::kRightMain) {
      block_from_ = std::min(block_from_, key_spawn_time_[k] - 22.0);
      block_to_ = std::max(block_to_, key_spawn_time_[k] + 18.0);
    }
  }
  // The merger: constant speed on the ramp, placed so that it reaches accel_start at t_a.
  {
    const double lead_time = 22.0;
    double s = lp.accel_start;
    for (double t = 0; t < lead_time; t += dt_) {
      const double g = std::hypot(1.0 - loc_.ReferenceCurvature(s) *
                                            loc_.CentreOffset(Corridor::kMerge, s),
                                  loc_.CentreSlope(Corridor::kMerge, s));
      s -= design_.merger_speed * dt_ / g;
    }
    merger_spawn_s_ = s;
    merger_spawn_time_ = t_a - lead_time;
  }
  next_arrival_[0] = t0_ + Uniform(rng_, 0.0, 2.0);
  next_arrival_[1] = t0_ + Uniform(rng_, 0.0, 2.0);

  const long total_steps =
      static_cast<long>(std::llround((params_.duration + params_.warmup) / dt_));
  const long frame0_step = static_cast<long>(std::llround(params_.warmup / dt_));
  for (step_ = 0; step_ < total_steps; ++step_) {
    const double t = Time(step_);
    Spawn(t);
    CheckCollisions(t);
    const long frame = step_ - frame0_step;
    if (frame >= 0 && frame < num_frames_) {
      for (Agent& a : agents_) {
        if (!a.alive) continue;
        // The drone sees the map area; tracking (and smoothing) runs a little beyond it, so
        // that the written tracks have no smoother start-up transients at the image border.
        constexpr double kMargin = 40.0;  // [m]
        const bool on_main = a.lane != Corridor::kMerge || a.in_lc;
        const double from = on_main ? 0.0 : lp.ramp_start;
        const double to = on_main ? lp.road_length : lp.taper_end;
        if (a.s < from - kMargin || a.s > to + kMargin) continue;
        const bool visible = a.s >= from && a.s <= to;
        const Vec2 xy = loc_.ToGlobal(a.s, a.d);
        a.log.push_back({static_cast<int>(frame), xy.x(), xy.y(), a.s, a.d, a.v, a.lane, a.in_lc,
                         a.lc_from, a.lc_to, visible});
      }
    }
    Snapshot& now = ring_[step_ % kSnapshotRing];
    BuildSnapshot(&now);
    if (!MergerLogic(now, t, why)) return false;
    MobilDecisions(now, t);
    for (Agent& a : agents_) {
      if (!a.alive) continue;
      const long delay = std::lround(a.drv.reaction_delay / dt_);
      const long delayed_step = std::max(0L, step_ - delay);
      const Snapshot& past = ring_[delayed_step % kSnapshotRing];
      const bool have_past = past.Pos(a.uid) >= 0;
      double acc = CarFollowing(a, have_past ? past : now);
      // Emergency: a critical situation now overrides the delayed perception.
      const double acc_now = CarFollowing(a, now);
      if (acc_now < -3.0) acc = std::min(acc, acc_now);
      if (a.merger) acc = std::min(acc, MergerScriptAccel(a, t));
      if (acc > -2.0) acc += a.noise;
      a.a = std::clamp(acc, -9.0, a.drv.idm.a_max + 0.5);
    }
    for (Agent& a : agents_) {
      if (a.alive) Integrate(a, t);
    }
  }
  if (merger_uid_ < 0 || arrival_frame_ < 0) {
    *why = "the merger did not reach the acceleration lane";
    return false;
  }
  if (!merger_lc_started_) {
    *why = "the merger did not change lanes";
    return false;
  }
  return true;
}


// Rauch-Tung-Striebel smoother with a constant-acceleration (white jerk) model for one axis of a
// track sampled every dt; measurement variance r [m^2], jerk spectral density q [m^2/s^5].
std::vector<double> RtsSmooth(const std::vector<double>& z, double dt, double r, double q) {
  const std::size_t n = z.size();
  using M3 = Eigen::Matrix3d;
  using V3 = Eigen::Vector3d;
  M3 F;
  F << 1, dt, 0.5 * dt * dt, 0, 1, dt, 0, 0, 1;
  M3 Q;
  const double d2 = dt * dt, d3 = d2 * dt, d4 = d3 * dt, d5 = d4 * dt;
  Q << d5 / 20, d4 / 8, d3 / 6, d4 / 8, d3 / 3, d2 / 2, d3 / 6, d2 / 2, dt;
  Q *= q;
  std::vector<V3> xf(n), xp(n);
  std::vector<M3> Pf(n), Pp(n);
  V3 x(z[0], n > 1 ? (z[1] - z[0]) / dt : 0.0, 0.0);
  M3 P = M3::Zero();
  P.diagonal() << r, 4.0, 4.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) {
      x = F * x;
      P = F * P * F.transpose() + Q;
    }
    xp[k] = x;
    Pp[k] = P;
    const double innovation = z[k] - x(0);
    const double s = P(0, 0) + r;
    const V3 gain = P.col(0) / s;
    x += gain * innovation;
    P -= gain * P.row(0);
    xf[k] = x;
    Pf[k] = P;
  }
  std::vector<double> out(n);
  V3 xs = xf[n - 1];
  out[n - 1] = xs(0);
  for (std::size_t k = n - 1; k-- > 0;) {
    const M3 C = Pf[k] * F.transpose() * Pp[k + 1].inverse();
    xs = xf[k] + C * (xs - xp[k + 1]);
    out[k] = xs(0);
  }
  return out;
}

// Rounds to `decimals` decimal places; dividing by the power of ten (not multiplying by its
// inverse) gives the double nearest to the decimal, whose shortest text has at most `decimals`
// decimals.
double RoundTo(double value, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::isfinite(value) ? std::round(value * scale) / scale : value;
}

// Central differences (one-sided at the ends).
std::vector<double> Differentiate(const std::vector<double>& x, double dt) {
  const std::size_t n = x.size();
  std::vector<double> d(n, 0.0);
  if (n < 2) return d;
  d[0] = (x[1] - x[0]) / dt;
  d[n - 1] = (x[n - 1] - x[n - 2]) / dt;
  for (std::size_t k = 1; k + 1 < n; ++k) d[k] = (x[k + 1] - x[k - 1]) / (2.0 * dt);
  return d;
}

// Centred moving average over [k - half, k + half], truncated at the ends of the track.
std::vector<double> CentredMovingAverage(const std::vector<double>& x, int half) {
  const int n = static_cast<int>(x.size());
  std::vector<double> out(x.size());
  for (int k = 0; k < n; ++k) {
    const int lo = std::max(0, k - half), hi = std::min(n - 1, k + half);
    double sum = 0.0;
    for (int j = lo; j <= hi; ++j) sum += x[j];
    out[k] = sum / (hi - lo + 1);
  }
  return out;
}

std::optional<Corridor> NeighbourCorridor(const SyntheticLocation& loc, Corridor c, Side side,
                                          double s) {
  const LocationParams& p = loc.params();
  switch (c) {
    case Corridor::kLeftMain:
      if (side == Side::kRight) return Corridor::kRightMain;
      return std::nullopt;
    case Corridor::kRightMain:
      if (side == Side::kLeft) return Corridor::kLeftMain;
      if (s >= p.accel_start && s <= p.taper_end) return Corridor::kMerge;
      return std::nullopt;
    case Corridor::kMerge:
      if (side == Side::kLeft && s >= p.accel_start) return Corridor::kRightMain;
      return std::nullopt;
    default:
      return std::nullopt;
  }
}

// Everything computed for one row before the neighbour relations are known.
struct RowData {
  int frame = 0;
  double x = 0, y = 0, heading = 0, vx = 0, vy = 0, ax = 0, ay = 0;
  double lon_v = 0, lat_v = 0, lon_a = 0, lat_a = 0, traveled = 0;
  double s = 0, d = 0;  // truth station / offset (longitudinal ordering)
  Corridor corridor = Corridor::kRightMain;
  std::int64_t lanelet = 0;
  double lat_offset = 0, lane_width = 0, lon_pos = 0, lanelet_length = 0;
  int lane_change = 0;
  double lead_dhw = std::numeric_limits<double>::quiet_NaN();
  double lead_dv = std::numeric_limits<double>::quiet_NaN();
  double lead_thw = std::numeric_limits<double>::quiet_NaN();
  double lead_ttc = std::numeric_limits<double>::quiet_NaN();
  int lead = -1, rear = -1, left_lead = -1, left_rear = -1, right_lead = -1, right_rear = -1;
  std::vector<int> left_alongside, right_alongside;
};

struct TrackData {
  int track_id = -1;
  int uid = -1;
  double length = 0, width = 0;
  bool truck = false;
  std::vector<RowData> rows;
};

}  // namespace

std::string ScenarioSummary::Describe() const {
  return fmt::format(
      "attempt {}, {} tracks, merger track {} at {:.1f} m/s; lane change starts {:.1f} s after "
      "start_frame (duration {:.1f} s), crosses into the target lane at {:.1f} s (station "
      "{:.0f} m); gaps at lane-change start: front {:.1f} m (leader {:.1f} m/s), rear {:.1f} m "
      "(follower {:.1f} m/s); {} target-lane vehicles within 150 m at start{}; min box "
      "separation {:.2f} m simulated, {:.2f} m written",
      attempt, num_tracks, merger_track_id, merger_speed_at_start, lane_change_start_time,
      lane_change_duration, merge_crossing_time, merge_crossing_station, front_gap_at_start,
      lead_speed_at_start, rear_gap_at_start, follower_speed_at_start, target_lane_vehicles,
      passing_vehicle_speed > 0 ? fmt::format("; passing vehicle at {:.1f} m/s",
                                              passing_vehicle_speed)
                                : std::string(),
      min_box_separation, min_output_separation);
}

std::vector<SyntheticScenario> PaperScenarios() {
  return {{ScenarioKind::kEarlyMerge, 93, "scenario1_early_merge",
           "synthetic; merging vehicle at ~18 m/s, three vehicles in the target lane, the human "
           "changes lane early (within ~4 s)"},
          {ScenarioKind::kDenseMerge, 94, "scenario2_dense_merge",
           "synthetic; merging vehicle at ~22 m/s, dense target lane, the human merges after "
           "~8 s"},
          {ScenarioKind::kLetPass, 95, "scenario3_let_pass",
           "synthetic; merging vehicle at ~20.5 m/s keeps its speed, lets a ~26 m/s vehicle in "
           "the target lane pass and merges behind it after ~8 s"}};
}

bool SimulateAttempt(const SyntheticLocation& location, const SyntheticScenario& spec,
                     const GeneratorParams& params, std::mt19937_64& rng,
                     GeneratedRecording* out, std::string* why) {
  const LocationParams& lp = location.params();
  const Design design = DesignFor(spec.kind);
  TrafficSim sim(location, spec, params, rng);
  if (!sim.Run(why)) return false;
  ScenarioSummary summary = sim.summary();
  const double dt = 1.0 / params.frame_rate;
  std::vector<Agent>& agents = sim.agents();
  const Agent& merger = agents[sim.merger_uid()];
  const int fa = sim.arrival_frame();
  auto at_frame = [](const Agent& a, int frame) -> const Truth* {
    if (a.log.empty() || frame < a.log.front().frame || frame > a.log.back().frame) {
      return nullptr;
    }
    return &a.log[frame - a.log.front().frame];
  };
  const Truth* m_arrival = at_frame(merger, fa);
  if (m_arrival == nullptr) {
    *why = "the merger is not recorded at its arrival";
    return false;
  }
  summary.merger_speed_at_start = m_arrival->v;
  // Boundary crossing (centre passes the dashed line d = 0).
  int crossing_frame = -1;
  for (const Truth& tr : merger.log) {
    if (tr.frame >= fa && tr.d >= 0.0) {
      crossing_frame = tr.frame;
      summary.merge_crossing_station = tr.s;
      break;
    }
  }
  if (crossing_frame < 0) {
    *why = "the merger never crossed into the target lane";
    return false;
  }
  summary.merge_crossing_time = (crossing_frame - fa) * dt;
  if (summary.merge_crossing_time < design.crossing_min ||
      summary.merge_crossing_time > design.crossing_max) {
    *why = fmt::format("merge crossing at {:.2f} s outside [{}, {}]", summary.merge_crossing_time,
                       design.crossing_min, design.crossing_max);
    return false;
  }
  const int lc_end_frame =
      fa + static_cast<int>(std::llround((summary.lane_change_start_time +
                                          summary.lane_change_duration) / dt));
  const Truth* m_end = at_frame(merger, lc_end_frame);
  if (m_end == nullptr || m_end->s > lp.taper_start) {
    *why = "the merger's lane change does not end before the taper";
    return false;
  }
  int target_count = 0;
  for (const Agent& a : agents) {
    if (a.uid == merger.uid) continue;
    const Truth* tr = at_frame(a, fa);
    if (tr == nullptr || std::abs(tr->s - m_arrival->s) > 150.0) continue;
    const bool in_target = tr->lane == Corridor::kRightMain ||
                           (tr->in_lc && (tr->lc_to == Corridor::kRightMain ||
                                          tr->lc_from == Corridor::kRightMain));
    if (in_target) ++target_count;
  }
  summary.target_lane_vehicles = target_count;
  if (target_count < design.min_target_vehicles || target_count > design.max_target_vehicles) {
    *why = fmt::format("{} target-lane vehicles near the merger (want {}..{})", target_count,
                       design.min_target_vehicles, design.max_target_vehicles);
    return false;
  }
  if (design.passing_key >= 0) {
    int key_uid = -1;
    int seen = 0;
    for (const Agent& a : agents) {
      if (a.key && !a.merger && seen++ == design.passing_key) key_uid = a.uid;
    }
    const Truth* tr = key_uid >= 0 ? at_frame(agents[key_uid], fa) : nullptr;
    if (tr == nullptr || tr->s > m_arrival->s - 10.0 || tr->v < 25.0 || tr->v > 27.0) {
      *why = "the passing vehicle is not behind the merger at ~26 m/s at the start";
      return false;
    }
    summary.passing_vehicle_speed = tr->v;
    const Truth* later = at_frame(merger, fa + static_cast<int>(10.0 / dt));
    if (later == nullptr || std::abs(later->v - m_arrival->v) > 0.6) {
      *why = "the merger does not keep its speed";
      return false;
    }
  }
  summary.min_box_separation = sim.min_separation();

  // ---- Tracks: jitter, smoothing, differentiation, lanelet columns --------------------------
  // First and one-past-last visible log entry of each agent.
  std::vector<std::pair<std::size_t, std::size_t>> visible_range(agents.size(), {0, 0});
  std::vector<int> order;
  for (const Agent& a : agents) {
    std::size_t first = a.log.size(), last = 0, count = 0;
    for (std::size_t k = 0; k < a.log.size(); ++k) {
      if (!a.log[k].visible) continue;
      first = std::min(first, k);
      last = k + 1;
      ++count;
    }
    if (count >= 13) {
      if (count != last - first) {
        throw GenerationError(fmt::format("synthetic recording {}: vehicle {} leaves and "
                                          "re-enters the recorded area", spec.recording_id, a.uid));
      }
      visible_range[a.uid] = {first, last};
      order.push_back(a.uid);
    }
  }
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    const int fx = agents[x].log[visible_range[x].first].frame;
    const int fy = agents[y].log[visible_range[y].first].frame;
    return fx != fy ? fx < fy : x < y;
  });
  std::vector<int> track_of(agents.size(), -1);
  std::vector<TrackData> tracks;
  for (int uid : order) {
    const Agent& a = agents[uid];
    for (std::size_t k = 1; k < a.log.size(); ++k) {
      if (a.log[k].frame != a.log[k - 1].frame + 1) {
        throw GenerationError(fmt::format("synthetic recording {}: vehicle {} has a gap in its "
                                          "log", spec.recording_id, uid));
      }
    }
    TrackData td;
    td.track_id = static_cast<int>(tracks.size());
    td.uid = uid;
    td.length = a.length;
    td.width = a.width;
    td.truck = a.truck;
    track_of[uid] = td.track_id;
    const std::size_t n = a.log.size();
    std::vector<double> tx(n), ty(n), mx(n), my(n), yaw(n);
    for (std::size_t k = 0; k < n; ++k) {
      tx[k] = a.log[k].x;
      ty[k] = a.log[k].y;
      mx[k] = tx[k] + Normal(rng, 0.0, params.jitter_sd);
      my[k] = ty[k] + Normal(rng, 0.0, params.jitter_sd);
    }
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t k0 = k == 0 ? 0 : k - 1, k1 = std::min(n - 1, k + 1);
      yaw[k] = std::atan2(ty[k1] - ty[k0], tx[k1] - tx[k0]) +
               Normal(rng, 0.0, params.heading_jitter_sd);
    }
    const double r = params.jitter_sd * params.jitter_sd;
    const std::vector<double> xs = RtsSmooth(mx, dt, r, 0.5);
    const std::vector<double> ys = RtsSmooth(my, dt, r, 0.5);
    const std::vector<double> vx = Differentiate(xs, dt), vy = Differentiate(ys, dt);
    const std::vector<double> ax = Differentiate(vx, dt), ay = Differentiate(vy, dt);
    const std::vector<double> heading = CentredMovingAverage(yaw, 8);
    std::vector<double> hint_p(kNumCorridors, -1.0);
    double traveled = 0.0;
    Corridor previous = Corridor::kRightMain;
    for (std::size_t k = visible_range[uid].first; k < visible_range[uid].second; ++k) {
      RowData row;
      row.frame = a.log[k].frame;
      row.x = xs[k];
      row.y = ys[k];
      row.heading = std::fmod(heading[k] + 4.0 * kPi, 2.0 * kPi);
      row.vx = vx[k];
      row.vy = vy[k];
      row.ax = ax[k];
      row.ay = ay[k];
      const double c = std::cos(heading[k]), sn = std::sin(heading[k]);
      row.lon_v = vx[k] * c + vy[k] * sn;
      row.lat_v = -vx[k] * sn + vy[k] * c;
      row.lon_a = ax[k] * c + ay[k] * sn;
      row.lat_a = -ax[k] * sn + ay[k] * c;
      if (k > visible_range[uid].first) traveled += std::hypot(xs[k] - xs[k - 1], ys[k] - ys[k - 1]);
      row.traveled = traveled;
      row.s = a.log[k].s;
      row.d = a.log[k].d;
      // The lanelet holding the (smoothed) centre, among the corridors the vehicle is in.
      std::vector<Corridor> candidates{a.log[k].lane};
      if (a.log[k].in_lc) candidates = {a.log[k].lc_from, a.log[k].lc_to};
      const Vec2 xy(row.x, row.y);
      double best_excess = kInf;
      for (Corridor cand : candidates) {
        const Lane& lane = location.lanes()[CorridorIndex(cand)];
        double& hint = hint_p[CorridorIndex(cand)];
        const LanePoint lp_point = hint < 0 ? lane.Project(xy) : lane.ProjectNear(xy, hint);
        hint = lp_point.p;
        const double width = lane.Width(lp_point.p);
        const double excess = std::abs(lp_point.d) - 0.5 * width;
        if (excess < best_excess) {
          best_excess = excess;
          const LaneletSpan& span = lane.SpanAt(lp_point.p);
          row.corridor = cand;
          row.lanelet = span.lanelet_id;
          row.lat_offset = lp_point.d;
          row.lane_width = width;
          row.lon_pos = lp_point.p - span.from_p;
          row.lanelet_length = span.to_p - span.from_p;
        }
      }
      if (best_excess > 0.05) {
        throw GenerationError(fmt::format(
            "synthetic recording {}: track {} at frame {} is {:.2f} m outside its lanelets",
            spec.recording_id, td.track_id, row.frame, best_excess));
      }
      row.lane_change = (k > visible_range[uid].first && row.corridor != previous) ? 1 : 0;
      previous = row.corridor;
      td.rows.push_back(std::move(row));
    }
    tracks.push_back(std::move(td));
  }

  // ---- Neighbour relations per frame ---------------------------------------------------------
  const int num_frames = static_cast<int>(std::llround(params.duration * params.frame_rate));
  std::vector<std::vector<std::pair<int, int>>> by_frame(num_frames);  // (track, row)
  for (const TrackData& td : tracks) {
    for (std::size_t k = 0; k < td.rows.size(); ++k) {
      by_frame[td.rows[k].frame].emplace_back(td.track_id, static_cast<int>(k));
    }
  }
  double min_output_separation = kInf;
  for (int f = 0; f < num_frames; ++f) {
    auto& present = by_frame[f];
    for (auto& [ti, ri] : present) {
      RowData& me = tracks[ti].rows[ri];
      const double g = 1.0 - location.ReferenceCurvature(me.s) * me.d;
      // Same lane: lead / rear.
      double best_ahead = kInf, best_behind = kInf;
      for (const auto& [tj, rj] : present) {
        if (tj == ti) continue;
        const RowData& o = tracks[tj].rows[rj];
        const double half = 0.5 * (tracks[ti].length + tracks[tj].length);
        const double gap_centre = (o.s - me.s) * g;
        if (o.corridor == me.corridor) {
          if (gap_centre > 0 && gap_centre < best_ahead) {
            best_ahead = gap_centre;
            me.lead = tj;
            me.lead_dhw = gap_centre - half;
            me.lead_dv = me.lon_v - o.lon_v;
          } else if (gap_centre <= 0 && -gap_centre < best_behind) {
            best_behind = -gap_centre;
            me.rear = tj;
          }
        }
      }
      if (me.lead >= 0) {
        me.lead_thw = me.lon_v > 0.1 ? me.lead_dhw / me.lon_v
                                     : std::numeric_limits<double>::quiet_NaN();
        me.lead_ttc = me.lead_dv > 0.0 ? me.lead_dhw / me.lead_dv
                                       : std::numeric_limits<double>::quiet_NaN();
      }
      for (Side side : {Side::kLeft, Side::kRight}) {
        const std::optional<Corridor> nb = NeighbourCorridor(location, me.corridor, side, me.s);
        if (!nb) continue;
        int lead = -1, rear = -1;
        double la = kInf, lb = kInf;
        std::vector<int> alongside;
        for (const auto& [tj, rj] : present) {
          if (tj == ti) continue;
          const RowData& o = tracks[tj].rows[rj];
          if (o.corridor != *nb) continue;
          const double half = 0.5 * (tracks[ti].length + tracks[tj].length);
          const double gap_centre = (o.s - me.s) * g;
          if (std::abs(gap_centre) < half) {
            alongside.push_back(tj);
          } else if (gap_centre > 0 && gap_centre < la) {
            la = gap_centre;
            lead = tj;
          } else if (gap_centre < 0 && -gap_centre < lb) {
            lb = -gap_centre;
            rear = tj;
          }
        }
        std::sort(alongside.begin(), alongside.end());
        if (side == Side::kLeft) {
          me.left_lead = lead;
          me.left_rear = rear;
          me.left_alongside = alongside;
        } else {
          me.right_lead = lead;
          me.right_rear = rear;
          me.right_alongside = alongside;
        }
      }
    }
    // No two written boxes may overlap.
    for (std::size_t i = 0; i < present.size(); ++i) {
      const TrackData& ta = tracks[present[i].first];
      const RowData& a = ta.rows[present[i].second];
      const OrientedBox ba{Vec2(a.x, a.y), a.heading, ta.length, ta.width};
      for (std::size_t j = i + 1; j < present.size(); ++j) {
        const TrackData& tb = tracks[present[j].first];
        const RowData& b = tb.rows[present[j].second];
        if (std::abs(a.s - b.s) > 30.0) continue;
        const OrientedBox bb{Vec2(b.x, b.y), b.heading, tb.length, tb.width};
        min_output_separation = std::min(min_output_separation, BoxSeparation(ba, bb));
        if (BoxesOverlap(ba, bb)) {
          throw GenerationError(fmt::format(
              "synthetic recording {}: written boxes of tracks {} and {} overlap at frame {}",
              spec.recording_id, ta.track_id, tb.track_id, f));
        }
      }
    }
  }
  summary.min_output_separation = min_output_separation;

  // ---- Assemble the Recording ----------------------------------------------------------------
  RecordingMeta meta;
  meta.recording_id = spec.recording_id;
  meta.location_id = lp.location_id;
  meta.frame_rate = params.frame_rate;
  meta.speed_limit = lp.speed_limit_kmh / 3.6;
  static const char* kWeekdays[] = {"monday", "tuesday", "wednesday", "thursday", "friday"};
  meta.weekday = kWeekdays[spec.recording_id % 5];
  meta.start_time = std::to_string(8 + spec.recording_id % 9);
  meta.duration = params.duration;
  meta.num_tracks = static_cast<int>(tracks.size());
  meta.num_vehicles = meta.num_tracks;
  meta.num_vrus = 0;
  const auto [lat, lon] = LocalToLatLon(location.ReferencePoint(0.5 * lp.road_length),
                                        lp.utm_origin);
  meta.lat_location = std::round(lat * 1e6) / 1e6;
  meta.lon_location = std::round(lon * 1e6) / 1e6;
  meta.x_utm_origin = lp.utm_origin.x;
  meta.y_utm_origin = lp.utm_origin.y;
  meta.ortho_px_to_meter = 0.0499967249445942;
  std::vector<TrackMeta> track_metas;
  TrackColumns columns;
  std::size_t total_rows = 0;
  for (const TrackData& td : tracks) total_rows += td.rows.size();
  columns.Reserve(total_rows);
  for (const TrackData& td : tracks) {
    TrackMeta tm;
    tm.track_id = td.track_id;
    tm.initial_frame = td.rows.front().frame;
    tm.final_frame = td.rows.back().frame;
    tm.num_frames = static_cast<int>(td.rows.size());
    tm.width = std::round(td.width * 1000.0) / 1000.0;
    tm.length = std::round(td.length * 1000.0) / 1000.0;
    tm.class_name = td.truck ? "truck" : "car";
    track_metas.push_back(tm);
    for (std::size_t k = 0; k < td.rows.size(); ++k) {
      RowData r = td.rows[k];
      // The dataset's precision: 1e-4 in every unit (m, m/s, m/s^2, s, deg).
      for (double* v : {&r.x, &r.y, &r.vx, &r.vy, &r.ax, &r.ay, &r.lon_v, &r.lat_v, &r.lon_a,
                        &r.lat_a, &r.traveled, &r.lat_offset, &r.lane_width, &r.lon_pos,
                        &r.lanelet_length, &r.lead_dhw, &r.lead_dv, &r.lead_thw, &r.lead_ttc}) {
        *v = RoundTo(*v, 4);
      }
      r.heading = yaml::DegreesToRadians(RoundTo(r.heading / yaml::kRadiansPerDegree, 4));
      if (r.heading >= 2.0 * kPi) r.heading = 0.0;
      TrackRow row;
      row.track_id = td.track_id;
      row.frame = r.frame;
      row.track_lifetime = static_cast<int>(k);
      row.x_center = r.x;
      row.y_center = r.y;
      row.heading = r.heading;
      row.width = tm.width;
      row.length = tm.length;
      row.x_velocity = r.vx;
      row.y_velocity = r.vy;
      row.x_acceleration = r.ax;
      row.y_acceleration = r.ay;
      row.lon_velocity = r.lon_v;
      row.lat_velocity = r.lat_v;
      row.lon_acceleration = r.lon_a;
      row.lat_acceleration = r.lat_a;
      row.traveled_distance = r.traveled;
      row.lat_lane_center_offset = std::span<const double>(&r.lat_offset, 1);
      row.lane_width = std::span<const double>(&r.lane_width, 1);
      row.lanelet_id = std::span<const std::int64_t>(&r.lanelet, 1);
      row.lane_change = r.lane_change;
      row.lon_lanelet_pos = std::span<const double>(&r.lon_pos, 1);
      row.lanelet_length = std::span<const double>(&r.lanelet_length, 1);
      row.lead_dhw = r.lead_dhw;
      row.lead_dv = r.lead_dv;
      row.lead_thw = r.lead_thw;
      row.lead_ttc = r.lead_ttc;
      row.lead_id = r.lead;
      row.rear_id = r.rear;
      row.left_lead_id = r.left_lead;
      row.left_rear_id = r.left_rear;
      row.left_alongside_id = r.left_alongside;
      row.right_lead_id = r.right_lead;
      row.right_rear_id = r.right_rear;
      row.right_alongside_id = r.right_alongside;
      columns.AppendRow(row);
    }
  }
  out->recording = Recording(meta, std::move(track_metas), std::move(columns), false);
  out->ego_track_id = track_of[merger.uid];
  out->start_frame = fa;
  out->duration_s = params.scenario_duration;
  out->target_lanelet_id =
      location.LaneletAtStation(Corridor::kRightMain, lp.accel_start + 1.0).id;
  summary.num_tracks = static_cast<int>(tracks.size());
  summary.merger_track_id = out->ego_track_id;
  out->lane_changes = sim.lane_changes();
  for (std::size_t i = 0; i < out->lane_changes.size(); ++i) {
    LaneChangeRecord& record = out->lane_changes[i];
    const int uid = sim.lc_agent()[i];
    const int track = track_of[uid];
    const int start_frame = static_cast<int>(std::llround(record.start_time / dt));
    if (track >= 0 && start_frame >= tracks[track].rows.front().frame &&
        start_frame <= tracks[track].rows.back().frame) {
      record.track_id = track;
    }
  }
  out->summary = summary;
  return true;
}

GeneratedRecording GenerateRecording(const SyntheticLocation& location, const SyntheticScenario& spec,
                                     const GeneratorParams& params) {
  std::string reasons;
  for (int attempt = 0; attempt < params.max_attempts; ++attempt) {
    std::seed_seq seq{static_cast<std::uint32_t>(params.seed & 0xffffffffu),
                      static_cast<std::uint32_t>(params.seed >> 32),
                      static_cast<std::uint32_t>(spec.recording_id),
                      static_cast<std::uint32_t>(attempt)};
    std::mt19937_64 rng(seq);
    GeneratedRecording out;
    std::string why;
    if (SimulateAttempt(location, spec, params, rng, &out, &why)) {
      out.summary.attempt = attempt;
      return out;
    }
    if (params.verbose) {
      fmt::print(stderr, "recording {} attempt {} rejected: {}\n", spec.recording_id, attempt,
                 why);
    }
    if (attempt < 5) reasons += "\n  attempt " + std::to_string(attempt) + ": " + why;
  }
  throw GenerationError(fmt::format("synthetic recording {} ({}): no attempt of {} met the "
                                    "scenario's criteria; first reasons:{}",
                                    spec.recording_id, spec.name, params.max_attempts, reasons));
}

std::string ScenarioYaml(const SyntheticLocation& location, const SyntheticScenario& spec,
                         const GeneratedRecording& generated, const std::string& dataset_dir) {
  const Lanelet2Map map =
      ParseLanelet2Map(Lanelet2OsmText(location), "synthetic location", location.params().utm_origin);
  Road road = BuildRoad(map);
  const mining::MinerMap miner_map(LoadedRoad{map, std::move(road)});
  const mining::RecordingMergeResult mined = mining::MineRecording(generated.recording, miner_map);
  const mining::MergeRecord* merge = nullptr;
  for (const mining::MergeRecord& m : mined.merges) {
    if (m.ego_track_id == generated.ego_track_id) merge = &m;
  }
  if (merge == nullptr) {
    throw GenerationError(fmt::format("recording {} ({}): the merge miner does not find the "
                                      "merger's (track {}) merge",
                                      spec.recording_id, spec.name, generated.ego_track_id));
  }
  std::string comment =
      "# Generated by generate_synthetic_exid (scenarios/synthetic_exid.h); do not edit. Its fields\n"
      "# are what mine_merges finds for the scripted merger.\n";
  std::string text = generated.summary.Describe();
  // Wrap the summary into comment lines of at most ~96 characters.
  std::string line = "#";
  std::istringstream words(text);
  std::string word;
  while (words >> word) {
    if (line.size() + 1 + word.size() > 96) {
      comment += line + "\n";
      line = "#";
    }
    line += " " + word;
  }
  comment += line + "\n";
  return comment + mining::MergeScenarioYaml(*merge, spec.name, spec.description, dataset_dir);
}

}  // namespace merge::synthetic
