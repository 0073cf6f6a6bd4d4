#pragma once
// Test helper: writes small lanelet2 OSM maps in ExiD style (JOSM-formatted XML, nodes with lat/lon
// and an `ele` tag, near Aachen in UTM zone 32N) from geometry given in the local frame.
// Node, way and relation ids are numbered independently from 1, so they overlap as in real ExiD
// maps.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "recordings/lanelet2/lanelet2_map.h"

namespace merge::testing {

/// A recording origin near lat 50.8, lon 6.1 (whole metres, as ExiD's recordingMeta gives it).
inline UtmOrigin AachenOrigin() {
  const Vec2 utm = LatLonToLocal(50.8, 6.1, UtmOrigin{});
  return UtmOrigin{std::round(utm.x()), std::round(utm.y())};
}

class OsmFixture {
 public:
  explicit OsmFixture(UtmOrigin origin = AachenOrigin()) : origin_(origin) {}

  const UtmOrigin& origin() const { return origin_; }

  /// Ids given to the next node, way and relation created (e.g. beyond 32 bits).
  void SetNextIds(std::int64_t node, std::int64_t way, std::int64_t relation) {
    next_node_ = node;
    next_way_ = way;
    next_relation_ = relation;
  }

  /// The node at local point xy (created once per position, to the millimetre).
  std::int64_t NodeAt(const Vec2& xy) {
    const auto key = std::make_pair(std::llround(xy.x() * 1000.0), std::llround(xy.y() * 1000.0));
    const auto it = node_by_position_.find(key);
    if (it != node_by_position_.end()) return it->second;
    const std::int64_t id = next_node_++;
    const auto [lat, lon] = LocalToLatLon(xy, origin_);
    char coordinates[96];
    std::snprintf(coordinates, sizeof(coordinates), "lat='%.11f' lon='%.11f'", lat, lon);
    nodes_ += "  <node id='" + std::to_string(id) + "' visible='true' version='1' " + coordinates +
              ">\n    <tag k='ele' v='0' />\n  </node>\n";
    node_by_position_[key] = id;
    return id;
  }

  /// A way through the given points, in the given order.
  std::int64_t Way(const std::vector<Vec2>& points, const std::string& type,
                   const std::string& subtype = "", const std::string& extra_tags = "") {
    std::vector<std::int64_t> ids;
    for (const Vec2& point : points) ids.push_back(NodeAt(point));
    return WayOfNodes(ids, type, subtype, extra_tags);
  }

  std::int64_t WayOfNodes(const std::vector<std::int64_t>& node_ids, const std::string& type,
                          const std::string& subtype = "", const std::string& extra_tags = "") {
    const std::int64_t id = next_way_++;
    std::string text = "  <way id='" + std::to_string(id) + "' visible='true' version='1'>\n";
    for (std::int64_t node : node_ids) text += "    <nd ref='" + std::to_string(node) + "' />\n";
    if (!subtype.empty()) text += Tag("subtype", subtype);
    text += Tag("type", type);
    text += extra_tags;
    ways_ += text + "  </way>\n";
    return id;
  }

  /// A straight line way from (x0, y) to (x1, y) with nodes every `spacing` metres.
  std::int64_t Line(double x0, double x1, double y, const std::string& type,
                    const std::string& subtype = "", double spacing = 10.0) {
    return Way(Straight(x0, x1, y, spacing), type, subtype);
  }

  static std::vector<Vec2> Straight(double x0, double x1, double y, double spacing = 10.0) {
    const int steps = std::max(1, static_cast<int>(std::lround(std::abs(x1 - x0) / spacing)));
    std::vector<Vec2> points;
    for (int k = 0; k <= steps; ++k) points.emplace_back(x0 + (x1 - x0) * k / steps, y);
    return points;
  }

  /// A lanelet relation; `tags` maps keys to values (type=lanelet is added). id 0: next free id.
  std::int64_t Lanelet(std::int64_t left_way, std::int64_t right_way,
                       const std::map<std::string, std::string>& tags = HighwayTags(),
                       std::int64_t id = 0) {
    if (id == 0) id = next_relation_++;
    std::string text =
        "  <relation id='" + std::to_string(id) + "' visible='true' version='1'>\n";
    text += "    <member type='way' ref='" + std::to_string(left_way) + "' role='left' />\n";
    text += "    <member type='way' ref='" + std::to_string(right_way) + "' role='right' />\n";
    for (const auto& [key, value] : tags) text += Tag(key, value);
    text += Tag("type", "lanelet");
    relations_ += text + "  </relation>\n";
    return id;
  }

  static std::map<std::string, std::string> HighwayTags() {
    return {{"location", "nonurban"}, {"one_way", "yes"}, {"region", "de"},
            {"subtype", "highway"}};
  }

  static std::string Tag(const std::string& key, const std::string& value) {
    return "    <tag k='" + key + "' v='" + value + "' />\n";
  }

  /// Extra relation text (regulatory elements, multipolygons) with the next relation id put in
  /// place of "@ID@".
  std::int64_t RawRelation(std::string body) {
    const std::int64_t id = next_relation_++;
    body.replace(body.find("@ID@"), 4, std::to_string(id));
    relations_ += body;
    return id;
  }

  std::string Text() const {
    return "<?xml version='1.0' encoding='UTF-8'?>\n<osm version='0.6' generator='JOSM'>\n" +
           nodes_ + ways_ + relations_ + "</osm>\n";
  }

  /// Writes the map into gtest's temporary directory (see WriteText) and returns the path.
  std::string Write(const std::string& name) const { return WriteText(name, Text()); }

  /// Writes `text` to gtest's temporary directory as <suite>.<test>_<name> (unique per test, so
  /// tests may run in parallel) and returns the path.
  static std::string WriteText(const std::string& name, const std::string& text) {
    std::string prefix = "merge_map_fixture_";
    if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info()) {
      prefix += std::string(info->test_suite_name()) + "." + info->name() + "_";
    }
    for (char& c : prefix) {
      if (c == '/') c = '_';
    }
    const std::string path = ::testing::TempDir() + prefix + name;
    std::ofstream file(path, std::ios::binary);
    file << text;
    return path;
  }

 private:
  UtmOrigin origin_;
  std::map<std::pair<long long, long long>, std::int64_t> node_by_position_;
  std::int64_t next_node_ = 1;
  std::int64_t next_way_ = 1;
  std::int64_t next_relation_ = 1;
  std::string nodes_, ways_, relations_;
};

}  // namespace merge::testing
