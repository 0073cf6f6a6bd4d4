#pragma once
// Reader for lanelet2 maps in OSM XML, as the ExiD dataset ships them
// (maps/lanelet2/<loc>_<name>/location<loc>.osm).
//
// Format (lanelet2_core/doc, LaneletPrimitives / LinestringTagging / LaneletAndAreaTagging):
//   <node id lat lon>   points; ExiD adds tags such as `ele`, which are kept but not used.
//   <way id><nd ref/>   line strings with tags type (line_thin, line_thick, road_border, virtual,
//                       curbstone, ...) and subtype (solid, dashed, solid_solid, dashed_solid,
//                       solid_dashed, ...).
//   <relation id>       lanelets (tag type=lanelet) with exactly one member way of role `left`
//                       and one of role `right`, plus tags (subtype highway / emergency_lane,
//                       location, one_way, speed_limit, region, ...). Other relations
//                       (regulatory elements, multipolygons) are skipped.
// Lanelet tags. Every tag is kept in MapLanelet::tags; an unknown tag is never an error. The
// tags the bench reads are validated here, and a malformed value is an error naming its line:
//   speed_limit           "100", "100 km/h", "27.8 m/s", "60 mph", or "none" (Autobahn sections
//                         without a limit, as real ExiD maps tag them: no limit, never 0)
//   one_way, onramp,      yes / no (also true / false, 1 / 0)
//   offramp, interchange
// type, subtype, region and location are free text (subtype highway / emergency_lane is read by
// the road builder).
// Node, way and relation ids are independent 64-bit namespaces (real ExiD maps reuse the same
// numbers for a node and a way), so each element type has its own id table.
//
// Bound orientation. A bound way may be stored in either direction. As lanelet2's loader does
// (geometry::align), the reader orients both bounds so that they run the same way and the left
// bound lies on the left of the driving direction: the right bound is first oriented to match the
// left one (by its end points), then both are reversed if the resulting outline (left forward,
// right backward) turns counter-clockwise, i.e. if the "left" bound would lie on the right.
// So the driving direction is the one in which the left bound is on the left, whatever the
// stored directions; one_way is kept as a tag (a one_way=no lanelet gets this one direction).
// A lanelet whose outline has zero area has no such direction and is rejected.
//
// Coordinates: nodes are projected to UTM zone 32 (northern hemisphere; the zone is forced, as
// ExiD's xUtmOrigin/yUtmOrigin are zone-32 values) with GeographicLib, minus the recording's
// UTM origin: the recording's local metric frame [m].

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "models/cubic_spline.h"

namespace merge {

/// Any problem reading a map file; the message names the file and the element (type and id).
class MapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The recording's UTM origin (ExiD recordingMeta xUtmOrigin / yUtmOrigin), zone 32N [m].
struct UtmOrigin {
  double x = 0.0;  ///< easting subtracted from every projected node [m]
  double y = 0.0;  ///< northing subtracted from every projected node [m]
};

/// The UTM zone every ExiD recording uses.
inline constexpr int kExidUtmZone = 32;

/// WGS84 lat/lon [deg] to the local frame: UTM zone 32N minus `origin` [m].
/// Throws MapError if the coordinates are invalid (|lat| > 90, or too far from zone 32).
Vec2 LatLonToLocal(double lat_deg, double lon_deg, const UtmOrigin& origin);

/// Inverse of LatLonToLocal: local frame [m] to WGS84 {lat, lon} [deg] (for map writers/tests).
std::pair<double, double> LocalToLatLon(const Vec2& local, const UtmOrigin& origin);

using OsmTags = std::map<std::string, std::string>;

/// Tag value or `fallback` when the tag is absent.
std::string TagOr(const OsmTags& tags, const std::string& key, const std::string& fallback = "");

struct MapNode {
  std::int64_t id = 0;
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  Vec2 xy = Vec2::Zero();  ///< local frame [m]
  OsmTags tags;
};

struct MapWay {
  std::int64_t id = 0;
  std::vector<std::int64_t> node_ids;  ///< in stored order
  OsmTags tags;
  std::string type() const { return TagOr(tags, "type"); }
  std::string subtype() const { return TagOr(tags, "subtype"); }
};

/// A lanelet relation with its bounds oriented in driving direction.
struct MapLanelet {
  std::int64_t id = 0;
  std::int64_t left_way = 0;   ///< id of the `left` member way
  std::int64_t right_way = 0;  ///< id of the `right` member way
  /// True when the way is stored opposite to the driving direction (lanelet2's "inverted").
  bool left_inverted = false;
  bool right_inverted = false;
  /// Bound node ids in driving direction (the member ways, reversed where inverted).
  std::vector<std::int64_t> left_nodes;
  std::vector<std::int64_t> right_nodes;
  OsmTags tags;  ///< all tags of the relation

  // The known tags, parsed and validated by the reader (see the header).
  /// speed_limit [m/s]: +infinity for "none" (no limit); std::nullopt when the tag is absent.
  std::optional<double> speed_limit_mps;
  bool one_way = true;       ///< one_way (lanelet2's default for a lanelet without it: yes)
  bool onramp = false;       ///< onramp=yes: an entry ramp or acceleration lane
  bool offramp = false;      ///< offramp=yes: an exit ramp or deceleration lane
  bool interchange = false;  ///< interchange=yes: a connector between two motorways

  std::string subtype() const { return TagOr(tags, "subtype"); }
};

/// Everything the reader keeps from a lanelet2 OSM file.
struct Lanelet2Map {
  std::string source;  ///< file name (or the name given to ParseLanelet2Map), used in messages
  UtmOrigin origin;
  std::unordered_map<std::int64_t, MapNode> nodes;
  std::unordered_map<std::int64_t, MapWay> ways;
  std::map<std::int64_t, MapLanelet> lanelets;  ///< ordered by id
  /// Relations that are not lanelets (regulatory elements, multipolygons, ...), skipped.
  std::vector<std::int64_t> skipped_relations;

  /// Element look-ups; throw MapError naming the source when the id is unknown.
  const MapNode& node(std::int64_t id) const;
  const MapWay& way(std::int64_t id) const;
  const MapLanelet& lanelet(std::int64_t id) const;

  /// Bound points of a lanelet in driving direction, local frame [m].
  std::vector<Vec2> LeftBound(std::int64_t lanelet_id) const;
  std::vector<Vec2> RightBound(std::int64_t lanelet_id) const;
};

/// Reads and validates a lanelet2 OSM file. Throws MapError (naming the file and the element) on
/// unreadable or malformed XML, a node without valid lat/lon, duplicate ids within one element
/// type, a way naming a missing node, a lanelet without exactly one left and one right way, a
/// lanelet naming a missing way, a bound with fewer than two points, or a map without lanelets.
Lanelet2Map LoadLanelet2Map(const std::string& osm_path, const UtmOrigin& origin);

/// As LoadLanelet2Map, from XML text in memory; `source_name` stands in for the file name.
Lanelet2Map ParseLanelet2Map(const std::string& xml_text, const std::string& source_name,
                             const UtmOrigin& origin);

/// lanelet2 speed_limit value ("100", "100 km/h", "27.8 m/s", "60 mph"; no unit means km/h)
/// in m/s; "none" (any case) is no limit: +infinity. Throws std::invalid_argument if the text is
/// neither "none" nor a non-negative number with one of these units.
double ParseSpeedLimit(const std::string& text);

/// An OSM boolean tag value: yes / true / 1 -> true, no / false / 0 -> false. Throws
/// std::invalid_argument for anything else.
bool ParseYesNo(const std::string& text);

}  // namespace merge
