#include "recordings/lanelet2/road_builder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <utility>

namespace merge {
namespace {

// lanelet2's LaneChangeType, in the stored direction of a way.
struct ChangeDirections {
  bool to_left = false;
  bool to_right = false;
};

// The longest lane BuildRoad accepts [m]: far more than any recorded motorway section.
constexpr double kMaxLaneLength = 50000.0;

double PolylineLength(const std::vector<Vec2>& points) {
  double length = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

bool IsYes(const std::string& value) { return value == "yes" || value == "true" || value == "1"; }

ChangeDirections WayChangeDirections(const MapWay& way) {
  const auto has = [&way](const char* key) { return way.tags.count(key) != 0; };
  if (has("lane_change")) {
    const bool yes = IsYes(TagOr(way.tags, "lane_change"));
    return {yes, yes};
  }
  if (has("lane_change:left") || has("lane_change:right")) {
    return {IsYes(TagOr(way.tags, "lane_change:left")),
            IsYes(TagOr(way.tags, "lane_change:right"))};
  }
  const std::string type = way.type();
  if (type == "virtual") return {true, true};  // documented deviation from lanelet2's default
  if (type != "line_thin" && type != "line_thick") return {};
  const std::string subtype = way.subtype();
  if (subtype == "dashed") return {true, true};
  if (subtype == "dashed_solid") return {false, true};
  if (subtype == "solid_dashed") return {true, false};
  return {};
}

void AddUnique(std::vector<std::int64_t>* ids, std::int64_t id) {
  if (std::find(ids->begin(), ids->end(), id) == ids->end()) ids->push_back(id);
}

std::string JoinIds(const std::vector<std::int64_t>& ids) {
  std::string text;
  for (std::size_t i = 0; i < ids.size(); ++i) text += (i ? ", " : "") + std::to_string(ids[i]);
  return text;
}

const std::vector<std::int64_t>& Lookup(const std::map<std::int64_t, std::vector<std::int64_t>>& m,
                                        std::int64_t id) {
  static const std::vector<std::int64_t> kNone;
  const auto it = m.find(id);
  return it == m.end() ? kNone : it->second;
}

}  // namespace

LaneletGraph BuildLaneletGraph(const Lanelet2Map& map) {
  LaneletGraph graph;
  // Lanelets by the node pair their bounds start at, and by (way, inverted) of each bound.
  std::map<std::pair<std::int64_t, std::int64_t>, std::vector<std::int64_t>> by_start;
  std::map<std::pair<std::int64_t, bool>, std::vector<std::int64_t>> by_left_way;
  std::map<std::pair<std::int64_t, bool>, std::vector<std::int64_t>> by_right_way;
  for (const auto& [id, lanelet] : map.lanelets) {
    by_start[{lanelet.left_nodes.front(), lanelet.right_nodes.front()}].push_back(id);
    by_left_way[{lanelet.left_way, lanelet.left_inverted}].push_back(id);
    by_right_way[{lanelet.right_way, lanelet.right_inverted}].push_back(id);
    graph.successors[id];
    graph.predecessors[id];
    graph.left[id];
    graph.right[id];
  }
  for (const auto& [id, lanelet] : map.lanelets) {
    const auto next = by_start.find({lanelet.left_nodes.back(), lanelet.right_nodes.back()});
    if (next != by_start.end()) {
      for (std::int64_t successor : next->second) {
        if (successor == id) continue;
        AddUnique(&graph.successors[id], successor);
        AddUnique(&graph.predecessors[successor], id);
      }
    }
    // j left of i: j.right is i.left in the same direction; j right of i: j.left is i.right.
    const auto left = by_right_way.find({lanelet.left_way, lanelet.left_inverted});
    if (left != by_right_way.end()) {
      for (std::int64_t neighbour : left->second) {
        if (neighbour != id) AddUnique(&graph.left[id], neighbour);
      }
    }
    const auto right = by_left_way.find({lanelet.right_way, lanelet.right_inverted});
    if (right != by_left_way.end()) {
      for (std::int64_t neighbour : right->second) {
        if (neighbour != id) AddUnique(&graph.right[id], neighbour);
      }
    }
  }
  for (auto* adjacency : {&graph.successors, &graph.predecessors, &graph.left, &graph.right}) {
    for (auto& [id, ids] : *adjacency) std::sort(ids.begin(), ids.end());
  }
  return graph;
}

std::vector<std::vector<std::int64_t>> BuildLaneChains(const Lanelet2Map& map,
                                                       const LaneletGraph& graph) {
  // next[i] = s when the lane continues from i into s: s is i's only successor and i is s's only
  // predecessor. This makes `next` injective, so the lanes are disjoint paths (or cycles).
  std::map<std::int64_t, std::int64_t> next;
  std::set<std::int64_t> continued_into;
  for (const auto& [id, lanelet] : map.lanelets) {
    const auto& successors = Lookup(graph.successors, id);
    if (successors.size() == 1 && Lookup(graph.predecessors, successors.front()).size() == 1) {
      next[id] = successors.front();
      continued_into.insert(successors.front());
    }
  }
  std::vector<std::vector<std::int64_t>> chains;
  std::set<std::int64_t> assigned;
  auto walk = [&](std::int64_t start) {
    std::vector<std::int64_t> chain;
    std::int64_t current = start;
    while (assigned.insert(current).second) {
      chain.push_back(current);
      const auto it = next.find(current);
      if (it == next.end()) break;
      current = it->second;
    }
    chains.push_back(std::move(chain));
  };
  for (const auto& [id, lanelet] : map.lanelets) {
    if (continued_into.count(id) == 0) walk(id);
  }
  // What is left are closed rings (every lanelet continued into); cut each at its smallest id.
  for (const auto& [id, lanelet] : map.lanelets) {
    if (assigned.count(id) == 0) walk(id);
  }
  std::sort(chains.begin(), chains.end(), [](const auto& a, const auto& b) {
    return *std::min_element(a.begin(), a.end()) < *std::min_element(b.begin(), b.end());
  });
  return chains;
}

bool LaneChangeAllowed(const Lanelet2Map& map, std::int64_t lanelet_id, Side side) {
  const MapLanelet& lanelet = map.lanelet(lanelet_id);
  const bool left_side = side == Side::kLeft;
  ChangeDirections directions =
      WayChangeDirections(map.way(left_side ? lanelet.left_way : lanelet.right_way));
  if (left_side ? lanelet.left_inverted : lanelet.right_inverted) {
    std::swap(directions.to_left, directions.to_right);
  }
  return left_side ? directions.to_left : directions.to_right;
}

Road BuildRoad(const Lanelet2Map& map) {
  const LaneletGraph graph = BuildLaneletGraph(map);
  const std::vector<std::vector<std::int64_t>> chains = BuildLaneChains(map, graph);

  std::vector<Lane> lanes;
  std::vector<LaneAttributes> attributes;
  std::map<std::int64_t, int> lane_of;
  lanes.reserve(chains.size());
  for (std::size_t index = 0; index < chains.size(); ++index) {
    const std::vector<std::int64_t>& chain = chains[index];
    std::vector<std::vector<Vec2>> left_chains, right_chains;
    double lane_length = 0.0;
    std::pair<double, std::int64_t> longest_bound{0.0, chain.front()};  // [m], lanelet
    for (std::int64_t id : chain) {
      left_chains.push_back(map.LeftBound(id));
      right_chains.push_back(map.RightBound(id));
      lane_of[id] = static_cast<int>(index);
      const double bound = std::max(PolylineLength(left_chains.back()),
                                    PolylineLength(right_chains.back()));
      lane_length += bound;
      longest_bound = std::max(longest_bound, std::make_pair(bound, id));
    }
    // The lane model samples its centreline every few centimetres: a node misplaced by hundreds
    // of kilometres would take minutes and gigabytes, so such a map is rejected here.
    if (!(lane_length <= kMaxLaneLength)) {
      throw MapError(fmt::format(
          "{}: lane {} (lanelet relations {}) is {:.1f} km long, more than the {:.0f} km a lane "
          "may span; lanelet relation {} has a {:.1f} km bound (a node far off the road?)",
          map.source, index, JoinIds(chain), lane_length / 1000.0, kMaxLaneLength / 1000.0,
          longest_bound.second, longest_bound.first / 1000.0));
    }
    try {
      lanes.emplace_back(static_cast<int>(index), std::move(left_chains), std::move(right_chains),
                         chain);
    } catch (const std::invalid_argument& error) {
      throw MapError(fmt::format("{}: cannot build lane {} from lanelet relations {}: {}",
                                 map.source, index, JoinIds(chain), error.what()));
    }

    LaneAttributes lane_attributes;
    lane_attributes.ends = Lookup(graph.successors, chain.back()).empty();
    for (std::int64_t id : chain) {
      const MapLanelet& lanelet = map.lanelet(id);
      lane_attributes.is_onramp |= lanelet.onramp;
      lane_attributes.is_offramp |= lanelet.offramp;
      lane_attributes.is_interchange |= lanelet.interchange;
      if (lanelet.subtype() == "emergency_lane") lane_attributes.is_shoulder = true;
      if (lanelet.speed_limit_mps) {
        lane_attributes.speed_limit_tagged = true;
        lane_attributes.speed_limit_mps =
            std::min(lane_attributes.speed_limit_mps, *lanelet.speed_limit_mps);
      }
    }
    attributes.push_back(lane_attributes);
  }

  std::vector<std::vector<NeighborInterval>> neighbors(lanes.size());
  for (const Lane& lane : lanes) {
    for (const Side side : {Side::kLeft, Side::kRight}) {
      std::vector<NeighborInterval> intervals;
      for (const LaneletSpan& span : lane.lanelets()) {
        const auto& adjacent =
            Lookup(side == Side::kLeft ? graph.left : graph.right, span.lanelet_id);
        for (std::int64_t neighbour : adjacent) {
          const int neighbour_lane = lane_of.at(neighbour);
          if (neighbour_lane == lane.index()) {
            throw MapError(fmt::format("{}: lanelet relation {} has lanelet {} of its own lane {} "
                                       "as its {} neighbour",
                                       map.source, span.lanelet_id, neighbour, lane.index(),
                                       ToString(side)));
          }
          const bool allowed = LaneChangeAllowed(map, span.lanelet_id, side);
          // Extend the previous interval when this span continues it unchanged.
          auto previous = std::find_if(intervals.rbegin(), intervals.rend(), [&](const auto& it) {
            return it.neighbor == neighbour_lane;
          });
          if (previous != intervals.rend() && previous->change_allowed == allowed &&
              std::abs(previous->to_p - span.from_p) < 1e-6) {
            previous->to_p = span.to_p;
          } else {
            intervals.push_back({side, neighbour_lane, span.from_p, span.to_p, allowed});
          }
        }
      }
      neighbors[lane.index()].insert(neighbors[lane.index()].end(), intervals.begin(),
                                     intervals.end());
    }
  }
  try {
    return Road(std::move(lanes), std::move(attributes), std::move(neighbors));
  } catch (const std::invalid_argument& error) {
    throw MapError(fmt::format("{}: {}", map.source, error.what()));
  }
}

LoadedRoad LoadRoad(const std::string& osm_path, double utm_origin_x, double utm_origin_y) {
  LoadedRoad loaded{LoadLanelet2Map(osm_path, UtmOrigin{utm_origin_x, utm_origin_y}), Road()};
  loaded.road = BuildRoad(loaded.map);
  return loaded;
}

}  // namespace merge
