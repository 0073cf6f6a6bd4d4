#include "recordings/lanelet2/lanelet2_map.h"

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/UTMUPS.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <pugixml.hpp>
#include <sstream>

namespace merge {
namespace {

// Line numbers for messages: byte offsets of line starts in the parsed text.
class LineIndex {
 public:
  explicit LineIndex(const std::string& text) {
    line_starts_.push_back(0);
    for (std::size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '\n') line_starts_.push_back(i + 1);
    }
  }
  // 1-based line and column of a byte offset.
  std::pair<std::size_t, std::size_t> LineColumn(std::ptrdiff_t offset) const {
    const auto position = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, offset));
    const auto it = std::upper_bound(line_starts_.begin(), line_starts_.end(), position);
    const std::size_t line = static_cast<std::size_t>(it - line_starts_.begin());
    return {line, position - line_starts_[line - 1] + 1};
  }

 private:
  std::vector<std::size_t> line_starts_;
};

bool ParseInt64(const char* text, std::int64_t* value) {
  const char* end = text + std::char_traits<char>::length(text);
  const auto [ptr, ec] = std::from_chars(text, end, *value);
  return ec == std::errc() && ptr == end && ptr != text;
}

bool ParseDouble(const char* text, double* value) {
  // strtod accepts leading whitespace and "nan"/"inf"; require a finite number and nothing else.
  if (*text == '\0' || std::isspace(static_cast<unsigned char>(*text))) return false;
  char* end = nullptr;
  *value = std::strtod(text, &end);
  return end != text && *end == '\0' && std::isfinite(*value);
}

bool IsDeleted(const pugi::xml_node& element) {
  // JOSM keeps deleted elements in the file with action='delete'; lanelet2 ignores them too.
  return std::string_view(element.attribute("action").value()) == "delete";
}

OsmTags ReadTags(const pugi::xml_node& element) {
  OsmTags tags;
  for (pugi::xml_node tag = element.child("tag"); tag; tag = tag.next_sibling("tag")) {
    tags[tag.attribute("k").value()] = tag.attribute("v").value();
  }
  return tags;
}

class MapParser {
 public:
  MapParser(const std::string& text, const std::string& source, const UtmOrigin& origin)
      : text_(text), lines_(text), source_(source) {
    map_.source = source;
    map_.origin = origin;
  }

  Lanelet2Map Parse() {
    pugi::xml_document document;
    const pugi::xml_parse_result result =
        document.load_buffer(text_.data(), text_.size(), pugi::parse_default, pugi::encoding_auto);
    if (!result) {
      const auto [line, column] = lines_.LineColumn(result.offset);
      throw MapError(fmt::format("{}:{}:{}: malformed XML: {}", source_, line, column,
                                 result.description()));
    }
    const pugi::xml_node osm = document.child("osm");
    if (!osm) {
      throw MapError(fmt::format("{}: not an OSM file: no <osm> root element", source_));
    }
    ReadNodes(osm);
    ReadWays(osm);
    ReadRelations(osm);
    if (map_.lanelets.empty()) {
      throw MapError(fmt::format(
          "{}: empty map: no lanelets (relations tagged type=lanelet); {} nodes, {} ways, {} other "
          "relations",
          source_, map_.nodes.size(), map_.ways.size(), map_.skipped_relations.size()));
    }
    return std::move(map_);
  }

 private:
  // "file:line" of an element, for messages.
  std::string Where(const pugi::xml_node& element) const {
    return fmt::format("{}:{}", source_, lines_.LineColumn(element.offset_debug()).first);
  }

  std::int64_t ReadId(const pugi::xml_node& element, const char* what) const {
    std::int64_t id = 0;
    const pugi::xml_attribute attribute = element.attribute("id");
    if (!attribute || !ParseInt64(attribute.value(), &id)) {
      throw MapError(fmt::format("{}: {} has a missing or invalid id '{}' (need a 64-bit integer)",
                                 Where(element), what, attribute.value()));
    }
    return id;
  }

  void ReadNodes(const pugi::xml_node& osm) {
    for (pugi::xml_node element = osm.child("node"); element;
         element = element.next_sibling("node")) {
      if (IsDeleted(element)) continue;
      MapNode node;
      node.id = ReadId(element, "node");
      for (const auto& [key, value] : {std::pair{"lat", &node.lat_deg}, {"lon", &node.lon_deg}}) {
        if (!ParseDouble(element.attribute(key).value(), value)) {
          throw MapError(fmt::format("{}: node {} has a missing or invalid {} '{}'",
                                     Where(element), node.id, key, element.attribute(key).value()));
        }
      }
      try {
        node.xy = LatLonToLocal(node.lat_deg, node.lon_deg, map_.origin);
      } catch (const MapError& error) {
        throw MapError(fmt::format("{}: node {}: {}", Where(element), node.id, error.what()));
      }
      node.tags = ReadTags(element);
      const std::int64_t id = node.id;
      if (!map_.nodes.emplace(id, std::move(node)).second) {
        throw MapError(fmt::format("{}: duplicate node id {}", Where(element), id));
      }
    }
  }

  void ReadWays(const pugi::xml_node& osm) {
    for (pugi::xml_node element = osm.child("way"); element;
         element = element.next_sibling("way")) {
      if (IsDeleted(element)) continue;
      MapWay way;
      way.id = ReadId(element, "way");
      for (pugi::xml_node nd = element.child("nd"); nd; nd = nd.next_sibling("nd")) {
        std::int64_t ref = 0;
        if (!ParseInt64(nd.attribute("ref").value(), &ref)) {
          throw MapError(fmt::format("{}: way {} has a node reference with invalid ref '{}'",
                                     Where(nd), way.id, nd.attribute("ref").value()));
        }
        if (map_.nodes.count(ref) == 0) {
          throw MapError(
              fmt::format("{}: way {} references missing node {}", Where(nd), way.id, ref));
        }
        way.node_ids.push_back(ref);
      }
      way.tags = ReadTags(element);
      const std::int64_t id = way.id;
      if (!map_.ways.emplace(id, std::move(way)).second) {
        throw MapError(fmt::format("{}: duplicate way id {}", Where(element), id));
      }
    }
  }

  void ReadRelations(const pugi::xml_node& osm) {
    for (pugi::xml_node element = osm.child("relation"); element;
         element = element.next_sibling("relation")) {
      if (IsDeleted(element)) continue;
      const std::int64_t id = ReadId(element, "relation");
      OsmTags tags = ReadTags(element);
      if (TagOr(tags, "type") != "lanelet") {
        // Regulatory elements, multipolygon areas, ...: not part of the lane topology.
        map_.skipped_relations.push_back(id);
        continue;
      }
      MapLanelet lanelet;
      lanelet.id = id;
      ReadKnownTags(element, &lanelet);
      lanelet.tags = std::move(tags);
      lanelet.left_way = BoundWay(element, id, "left");
      lanelet.right_way = BoundWay(element, id, "right");
      OrientBounds(element, &lanelet);
      if (!map_.lanelets.emplace(id, std::move(lanelet)).second) {
        throw MapError(fmt::format("{}: duplicate lanelet relation id {}", Where(element), id));
      }
    }
  }

  // Parses the lanelet tags the bench reads (see the header); a malformed value names the line
  // of its <tag> element.
  void ReadKnownTags(const pugi::xml_node& element, MapLanelet* lanelet) const {
    for (pugi::xml_node tag = element.child("tag"); tag; tag = tag.next_sibling("tag")) {
      const std::string key = tag.attribute("k").value();
      const std::string value = tag.attribute("v").value();
      bool* flag = key == "one_way"       ? &lanelet->one_way
                   : key == "onramp"      ? &lanelet->onramp
                   : key == "offramp"     ? &lanelet->offramp
                   : key == "interchange" ? &lanelet->interchange
                                          : nullptr;
      try {
        if (flag != nullptr) {
          *flag = ParseYesNo(value);
        } else if (key == "speed_limit") {
          lanelet->speed_limit_mps = ParseSpeedLimit(value);
        }
      } catch (const std::invalid_argument& error) {
        throw MapError(fmt::format("{}: lanelet relation {}: tag '{}': {}", Where(tag),
                                   lanelet->id, key, error.what()));
      }
    }
  }

  // The way id of the single member with `role`; checks that it exists with >= 2 nodes.
  std::int64_t BoundWay(const pugi::xml_node& element, std::int64_t id, const char* role) const {
    pugi::xml_node found;
    int count = 0;
    for (pugi::xml_node member = element.child("member"); member;
         member = member.next_sibling("member")) {
      if (std::string_view(member.attribute("role").value()) == role) {
        found = member;
        ++count;
      }
    }
    if (count != 1) {
      throw MapError(fmt::format("{}: lanelet relation {} has {} members with role '{}', needs "
                                 "exactly one",
                                 Where(element), id, count, role));
    }
    if (std::string_view(found.attribute("type").value()) != "way") {
      throw MapError(fmt::format("{}: lanelet relation {}: the {} bound member is a '{}', must be "
                                 "a way",
                                 Where(found), id, role, found.attribute("type").value()));
    }
    std::int64_t ref = 0;
    if (!ParseInt64(found.attribute("ref").value(), &ref)) {
      throw MapError(fmt::format("{}: lanelet relation {}: the {} bound has an invalid ref '{}'",
                                 Where(found), id, role, found.attribute("ref").value()));
    }
    const auto way = map_.ways.find(ref);
    if (way == map_.ways.end()) {
      throw MapError(fmt::format("{}: lanelet relation {} references missing way {} (role {})",
                                 Where(found), id, ref, role));
    }
    std::size_t distinct = way->second.node_ids.empty() ? 0 : 1;
    for (std::size_t i = 1; i < way->second.node_ids.size(); ++i) {
      if (way->second.node_ids[i] != way->second.node_ids[i - 1]) ++distinct;
    }
    if (distinct < 2) {
      throw MapError(
          fmt::format("{}: lanelet relation {}: {} bound way {} has {} point(s), a bound "
                      "needs at least two",
                      Where(found), id, role, ref, distinct));
    }
    return ref;
  }

  std::vector<Vec2> Points(const std::vector<std::int64_t>& node_ids) const {
    std::vector<Vec2> points;
    points.reserve(node_ids.size());
    for (std::int64_t node_id : node_ids) points.push_back(map_.nodes.at(node_id).xy);
    return points;
  }

  // Orients both bounds in driving direction (see the header): right matched to left by end
  // points, then both flipped if the outline left-forward + right-backward is counter-clockwise.
  void OrientBounds(const pugi::xml_node& element, MapLanelet* lanelet) const {
    std::vector<std::int64_t> left = map_.ways.at(lanelet->left_way).node_ids;
    std::vector<std::int64_t> right = map_.ways.at(lanelet->right_way).node_ids;
    std::vector<Vec2> left_points = Points(left);
    std::vector<Vec2> right_points = Points(right);
    bool right_flipped = false;
    const double same = (left_points.front() - right_points.front()).norm() +
                        (left_points.back() - right_points.back()).norm();
    const double crossed = (left_points.front() - right_points.back()).norm() +
                           (left_points.back() - right_points.front()).norm();
    if (crossed < same) {
      std::reverse(right.begin(), right.end());
      std::reverse(right_points.begin(), right_points.end());
      right_flipped = true;
    }
    // Shoelace over the ring left[0..n], right[m..0]: negative (clockwise) when left is on the
    // left of the direction of travel.
    std::vector<Vec2> ring = left_points;
    ring.insert(ring.end(), right_points.rbegin(), right_points.rend());
    const Vec2 reference = ring.front();  // subtract for numerical conditioning
    double twice_area = 0.0;
    for (std::size_t i = 0; i < ring.size(); ++i) {
      const Vec2 a = ring[i] - reference;
      const Vec2 b = ring[(i + 1) % ring.size()] - reference;
      twice_area += a.x() * b.y() - a.y() * b.x();
    }
    if (std::abs(twice_area) < 1e-9) {
      throw MapError(fmt::format("{}: lanelet relation {} has zero area: its left way {} and right "
                                 "way {} coincide, so its driving direction is undefined",
                                 Where(element), lanelet->id, lanelet->left_way,
                                 lanelet->right_way));
    }
    bool left_flipped = false;
    if (twice_area > 0.0) {
      std::reverse(left.begin(), left.end());
      std::reverse(right.begin(), right.end());
      left_flipped = true;
      right_flipped = !right_flipped;
    }
    lanelet->left_nodes = std::move(left);
    lanelet->right_nodes = std::move(right);
    lanelet->left_inverted = left_flipped;
    lanelet->right_inverted = right_flipped;
  }

  const std::string& text_;
  LineIndex lines_;
  std::string source_;
  Lanelet2Map map_;
};

}  // namespace

Vec2 LatLonToLocal(double lat_deg, double lon_deg, const UtmOrigin& origin) {
  int zone = 0;
  bool northp = true;
  double x = 0.0;
  double y = 0.0;
  try {
    GeographicLib::UTMUPS::Forward(lat_deg, lon_deg, zone, northp, x, y, kExidUtmZone);
  } catch (const GeographicLib::GeographicErr& error) {
    throw MapError(fmt::format("cannot project lat {} lon {} to UTM zone {}: {}", lat_deg, lon_deg,
                               kExidUtmZone, error.what()));
  }
  if (!northp) {
    throw MapError(fmt::format("lat {} lon {} is south of the equator; ExiD maps use UTM zone "
                               "{}N",
                               lat_deg, lon_deg, kExidUtmZone));
  }
  return {x - origin.x, y - origin.y};
}

std::pair<double, double> LocalToLatLon(const Vec2& local, const UtmOrigin& origin) {
  double lat = 0.0;
  double lon = 0.0;
  GeographicLib::UTMUPS::Reverse(kExidUtmZone, true, local.x() + origin.x, local.y() + origin.y,
                                 lat, lon);
  return {lat, lon};
}

std::string TagOr(const OsmTags& tags, const std::string& key, const std::string& fallback) {
  const auto it = tags.find(key);
  return it == tags.end() ? fallback : it->second;
}

const MapNode& Lanelet2Map::node(std::int64_t id) const {
  const auto it = nodes.find(id);
  if (it == nodes.end()) throw MapError(fmt::format("{}: no node {}", source, id));
  return it->second;
}

const MapWay& Lanelet2Map::way(std::int64_t id) const {
  const auto it = ways.find(id);
  if (it == ways.end()) throw MapError(fmt::format("{}: no way {}", source, id));
  return it->second;
}

const MapLanelet& Lanelet2Map::lanelet(std::int64_t id) const {
  const auto it = lanelets.find(id);
  if (it == lanelets.end()) throw MapError(fmt::format("{}: no lanelet relation {}", source, id));
  return it->second;
}

std::vector<Vec2> Lanelet2Map::LeftBound(std::int64_t lanelet_id) const {
  std::vector<Vec2> points;
  for (std::int64_t node_id : lanelet(lanelet_id).left_nodes) points.push_back(node(node_id).xy);
  return points;
}

std::vector<Vec2> Lanelet2Map::RightBound(std::int64_t lanelet_id) const {
  std::vector<Vec2> points;
  for (std::int64_t node_id : lanelet(lanelet_id).right_nodes) points.push_back(node(node_id).xy);
  return points;
}

Lanelet2Map ParseLanelet2Map(const std::string& xml_text, const std::string& source_name,
                             const UtmOrigin& origin) {
  return MapParser(xml_text, source_name, origin).Parse();
}

Lanelet2Map LoadLanelet2Map(const std::string& osm_path, const UtmOrigin& origin) {
  std::ifstream file(osm_path, std::ios::binary);
  if (!file) throw MapError(fmt::format("{}: cannot open map file", osm_path));
  std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (file.bad()) throw MapError(fmt::format("{}: error reading map file", osm_path));
  return ParseLanelet2Map(text, osm_path, origin);
}

namespace {

std::string LowerTrimmed(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (!std::isspace(static_cast<unsigned char>(c))) {
      out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    }
  }
  return out;
}

}  // namespace

bool ParseYesNo(const std::string& text) {
  const std::string value = LowerTrimmed(text);
  if (value == "yes" || value == "true" || value == "1") return true;
  if (value == "no" || value == "false" || value == "0") return false;
  throw std::invalid_argument("'" + text + "' is not yes or no (also true/false, 1/0)");
}

double ParseSpeedLimit(const std::string& text) {
  // Real ExiD maps tag Autobahn sections without a limit speed_limit="none".
  if (LowerTrimmed(text) == "none") return std::numeric_limits<double>::infinity();
  std::size_t begin = 0;
  while (begin < text.size() && std::isspace(static_cast<unsigned char>(text[begin]))) ++begin;
  std::size_t end = begin;
  while (end < text.size() &&
         (std::isdigit(static_cast<unsigned char>(text[end])) || text[end] == '.')) {
    ++end;
  }
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data() + begin, text.data() + end, value);
  if (end == begin || ec != std::errc() || ptr != text.data() + end || !std::isfinite(value)) {
    throw std::invalid_argument("speed limit '" + text +
                                "' is neither 'none' nor a number with optional unit");
  }
  std::string unit;
  for (std::size_t i = end; i < text.size(); ++i) {
    if (!std::isspace(static_cast<unsigned char>(text[i]))) {
      unit.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(text[i]))));
    }
  }
  if (unit.empty() || unit == "km/h" || unit == "kmh" || unit == "kph") return value / 3.6;
  if (unit == "m/s" || unit == "mps") return value;
  if (unit == "mph") return value * 0.44704;
  throw std::invalid_argument("speed limit '" + text + "' has unknown unit '" + unit +
                              "' (use km/h, m/s or mph)");
}

}  // namespace merge
