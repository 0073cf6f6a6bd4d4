#pragma once
// From a lanelet2 map to the paper's road model (merge::Road): lanes as chains of lanelets and
// their neighbour relations as functions of p.
//
// Lanelet graph (all by element id, bounds oriented in driving direction):
//   successor    j follows i when j's left and right bounds start at the nodes where i's left and
//                right bounds end (lanelet2's geometry::follows).
//   left / right j is i's left neighbour when j's right bound is the same way as i's left bound,
//                traversed in the same direction (lanelet2's geometry::leftOf); right likewise
//                (j.left == i.right). Lanelets sharing a way in opposite directions (oncoming
//                traffic) are not neighbours.
// Lanes: every lanelet belongs to exactly one lane. A lane continues from a lanelet into its
// successor while that successor is unique and has this lanelet as its only predecessor;
// otherwise (a split or merge point) the lane ends there and new lanes begin. Lanes are ordered
// by their smallest lanelet id, so lane indices are deterministic for a given map.
//
// Lane attributes (documented rules):
//   ends        the lane's last lanelet has no successor (e.g. the merge lane's taper).
//   is_onramp   some lanelet of the lane has the tag onramp=yes (also true/1); likewise
//               is_offramp (offramp=yes) and is_interchange (interchange=yes).
//   is_shoulder some lanelet of the lane has subtype=emergency_lane.
//   speed_limit the smallest speed_limit tag over the lane's lanelets [m/s]; +infinity when
//               every tag says none or the lane has no tag (speed_limit_tagged tells which).
// Neighbour intervals: for each lanelet of a lane with a neighbour lanelet on a side, the
// lanelet's p span on the owning lane; consecutive spans with the same neighbour lane and the
// same change_allowed are merged. change_allowed is lanelet2's lane-change rule for the shared
// bound (GenericTrafficRules::laneChangeType): the tags lane_change (both directions) or
// lane_change:left / lane_change:right (each read on its own, absent = no) if present; else
// line_thin/line_thick `dashed` allows both directions, `dashed_solid` only a change to the right
// and `solid_dashed` only to the left (both in the way's stored direction, swapped when the bound
// is inverted); every other marking (solid, solid_solid, road_border, curbstone, ...) forbids it.
// Deviation from lanelet2's default: `virtual` bounds allow a change (they separate lanes without
// any marking).

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "models/road.h"
#include "recordings/lanelet2/lanelet2_map.h"

namespace merge {

/// Adjacency of the lanelets (ids), each list sorted ascending.
struct LaneletGraph {
  std::map<std::int64_t, std::vector<std::int64_t>> successors;
  std::map<std::int64_t, std::vector<std::int64_t>> predecessors;
  std::map<std::int64_t, std::vector<std::int64_t>> left;   ///< left neighbours
  std::map<std::int64_t, std::vector<std::int64_t>> right;  ///< right neighbours
};

LaneletGraph BuildLaneletGraph(const Lanelet2Map& map);

/// Lanelet id chains in driving direction, one per lane, in lane-index order (see the header).
std::vector<std::vector<std::int64_t>> BuildLaneChains(const Lanelet2Map& map,
                                                       const LaneletGraph& graph);

/// Whether a vehicle in `lanelet_id` may cross its bound on `side` (lanelet2 rule, see header).
bool LaneChangeAllowed(const Lanelet2Map& map, std::int64_t lanelet_id, Side side);

/// The road of a map. Throws MapError (naming the map and the lanelets) if a lane cannot be
/// built (e.g. a bound collapses to a single point) or is longer than 50 km (a misplaced node).
/// Tag values were validated by the map reader.
Road BuildRoad(const Lanelet2Map& map);

/// A loaded map: the raw lanelet2 structure (ids, tags) and the road built from it.
struct LoadedRoad {
  Lanelet2Map map;
  Road road;
};

/// Loads `osm_path` in the recording's local frame (UTM zone 32N minus the origin [m]) and builds
/// its road. Throws MapError on bad input, naming the file and the element.
LoadedRoad LoadRoad(const std::string& osm_path, double utm_origin_x, double utm_origin_y);

}  // namespace merge
