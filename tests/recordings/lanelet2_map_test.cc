#include "recordings/lanelet2/lanelet2_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "tests/recordings/osm_fixture.h"

namespace merge {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::OsmFixture;

// The message of the MapError `load` throws (fails the test if it throws nothing or another type).
template <typename Load>
std::string MapErrorMessage(Load load) {
  try {
    load();
  } catch (const MapError& error) {
    const std::runtime_error& as_runtime_error = error;  // MapError is a runtime_error
    return as_runtime_error.what();
  } catch (const std::exception& error) {
    ADD_FAILURE() << "expected MapError, got: " << error.what();
    return {};
  }
  ADD_FAILURE() << "expected MapError, nothing thrown";
  return {};
}

std::string LoadErrorOf(const std::string& name, const std::string& text) {
  const std::string path = OsmFixture::WriteText(name, text);
  return MapErrorMessage([&] { LoadLanelet2Map(path, testing::AachenOrigin()); });
}

TEST(ProjectionTest, LocalRoundTripAndMetricScale) {
  const UtmOrigin origin = testing::AachenOrigin();
  // The origin lies within a metre of lat 50.8 lon 6.1 (it is that point rounded to metres).
  EXPECT_LT(LatLonToLocal(50.8, 6.1, origin).norm(), 1.0);
  for (const Vec2& local : {Vec2(0.0, 0.0), Vec2(1234.5, -678.9), Vec2(-3000.0, 2500.0)}) {
    const auto [lat, lon] = LocalToLatLon(local, origin);
    EXPECT_NEAR((LatLonToLocal(lat, lon, origin) - local).norm(), 0.0, 1e-6);
  }
  // 0.01 deg of latitude is about 1113 m on the ground at 50.8 N; UTM scale is within 0.1% here.
  const Vec2 south = LatLonToLocal(50.80, 6.1, origin);
  const Vec2 north = LatLonToLocal(50.81, 6.1, origin);
  EXPECT_NEAR((north - south).norm(), 1113.0, 2.0);
  EXPECT_GT(north.y() - south.y(), 1110.0);
  // The zone is forced to 32 even west of 6 deg E (standard zone 31): coordinates stay continuous.
  const Vec2 west = LatLonToLocal(50.8, 5.99, origin);
  const Vec2 east = LatLonToLocal(50.8, 6.01, origin);
  EXPECT_NEAR((east - west).norm(), 0.02 * 111320.0 * std::cos(50.8 * M_PI / 180.0), 10.0);
  EXPECT_THROW(LatLonToLocal(95.0, 6.1, origin), MapError);
}

TEST(ParseSpeedLimitTest, UnitsOfLanelet2) {
  EXPECT_NEAR(ParseSpeedLimit("130"), 130.0 / 3.6, 1e-12);
  EXPECT_NEAR(ParseSpeedLimit("100 km/h"), 100.0 / 3.6, 1e-12);
  EXPECT_NEAR(ParseSpeedLimit("80kmh"), 80.0 / 3.6, 1e-12);
  EXPECT_NEAR(ParseSpeedLimit("27.5 m/s"), 27.5, 1e-12);
  EXPECT_NEAR(ParseSpeedLimit("60 mph"), 26.8224, 1e-9);
  // Autobahn sections without a limit (real ExiD maps): no limit, never 0, never an error.
  EXPECT_EQ(ParseSpeedLimit("none"), std::numeric_limits<double>::infinity());
  EXPECT_EQ(ParseSpeedLimit(" None "), std::numeric_limits<double>::infinity());
  EXPECT_THROW(ParseSpeedLimit("nonesuch"), std::invalid_argument);
  EXPECT_THROW(ParseSpeedLimit("fast"), std::invalid_argument);
  EXPECT_THROW(ParseSpeedLimit("-5"), std::invalid_argument);
  EXPECT_THROW(ParseSpeedLimit("50 knots"), std::invalid_argument);
  EXPECT_THROW(ParseSpeedLimit(""), std::invalid_argument);
}

// Two lanelets of one lane plus the clutter of a real ExiD file: overlapping ids, ele tags, a
// regulatory element, a multipolygon and a JOSM-deleted node.
TEST(Lanelet2MapTest, ReadsExidStyleMapWithOverlappingIds) {
  OsmFixture osm;
  const std::int64_t left1 = osm.Line(0, 50, 3.75, "road_border");
  const std::int64_t right1 = osm.Line(0, 50, 0, "line_thin", "solid");
  const std::int64_t left2 = osm.Line(50, 100, 3.75, "road_border");
  const std::int64_t right2 = osm.Line(50, 100, 0, "line_thin", "dashed");
  auto tags = OsmFixture::HighwayTags();
  tags["speed_limit"] = "120";
  const std::int64_t first = osm.Lanelet(left1, right1, tags);
  const std::int64_t second = osm.Lanelet(left2, right2);
  const std::int64_t speed_sign = osm.RawRelation(
      "  <relation id='@ID@' visible='true' version='1'>\n"
      "    <member type='relation' ref='1' role='refers' />\n"
      "    <tag k='subtype' v='speed_limit' />\n"
      "    <tag k='type' v='regulatory_element' />\n  </relation>\n");
  const std::int64_t area = osm.RawRelation(
      "  <relation id='@ID@' visible='true' version='1'>\n"
      "    <member type='way' ref='123456' role='outer' />\n"
      "    <tag k='type' v='multipolygon' />\n  </relation>\n");
  std::string text = osm.Text();
  text.insert(text.find("</osm>"),
              "  <node id='1' action='delete' visible='true' version='2' lat='0' lon='0' />\n");
  const std::string path = OsmFixture::WriteText("exid_style.osm", text);

  const Lanelet2Map map = LoadLanelet2Map(path, osm.origin());
  EXPECT_EQ(map.source, path);
  // Node 1, way 1 and relation 1 all exist and are different elements.
  ASSERT_EQ(first, 1);
  ASSERT_EQ(left1, 1);
  EXPECT_TRUE(map.nodes.count(1));
  EXPECT_NEAR((map.node(1).xy - Vec2(0, 3.75)).norm(), 0.0, 1e-4);
  EXPECT_EQ(map.node(1).tags.at("ele"), "0");
  EXPECT_EQ(map.way(1).type(), "road_border");
  EXPECT_EQ(map.way(right1).subtype(), "solid");
  EXPECT_EQ(map.way(right2).subtype(), "dashed");
  EXPECT_EQ(map.nodes.size(), 22u);  // 2 x (6 + 6) points with shared ends at x = 50
  EXPECT_EQ(map.ways.size(), 4u);
  ASSERT_EQ(map.lanelets.size(), 2u);
  EXPECT_THAT(map.skipped_relations, ElementsAre(speed_sign, area));

  const MapLanelet& lanelet = map.lanelet(first);
  EXPECT_EQ(lanelet.left_way, left1);
  EXPECT_EQ(lanelet.right_way, right1);
  EXPECT_FALSE(lanelet.left_inverted);
  EXPECT_FALSE(lanelet.right_inverted);
  EXPECT_EQ(lanelet.subtype(), "highway");
  EXPECT_EQ(lanelet.tags.at("location"), "nonurban");
  EXPECT_EQ(lanelet.tags.at("one_way"), "yes");
  EXPECT_EQ(lanelet.tags.at("region"), "de");
  EXPECT_EQ(lanelet.tags.at("speed_limit"), "120");
  EXPECT_EQ(lanelet.tags.at("type"), "lanelet");
  EXPECT_EQ(lanelet.left_nodes, map.way(left1).node_ids);
  const std::vector<Vec2> left_points = map.LeftBound(second);
  ASSERT_EQ(left_points.size(), 6u);
  EXPECT_NEAR((left_points.front() - Vec2(50, 3.75)).norm(), 0.0, 1e-4);
  EXPECT_NEAR((left_points.back() - Vec2(100, 3.75)).norm(), 0.0, 1e-4);
  EXPECT_NEAR((map.RightBound(second).back() - Vec2(100, 0)).norm(), 0.0, 1e-4);
  EXPECT_THROW(map.lanelet(99), MapError);
}

TEST(Lanelet2MapTest, IdsBeyond32Bits) {
  OsmFixture osm;
  osm.SetNextIds(4'000'000'000'001, 5'000'000'000, 9'000'000'000'123);
  const std::int64_t left = osm.Line(0, 30, 3.75, "line_thin", "solid");
  const std::int64_t right = osm.Line(0, 30, 0, "line_thin", "solid");
  const std::int64_t id = osm.Lanelet(left, right);
  const Lanelet2Map map = ParseLanelet2Map(osm.Text(), "big_ids.osm", osm.origin());
  EXPECT_EQ(id, 9'000'000'000'123);
  EXPECT_EQ(map.lanelet(id).left_way, 5'000'000'000);
  EXPECT_EQ(map.lanelet(id).left_nodes.front(), 4'000'000'000'001);
}

// lanelet2 orients the bounds geometrically (geometry::align): whichever way a bound is stored,
// the lanelet's left bound ends up on the left of the driving direction.
TEST(Lanelet2MapTest, OrientsInvertedBounds) {
  OsmFixture osm;
  const auto forward = [](double y) { return OsmFixture::Straight(0, 100, y); };
  const auto backward = [](double y) { return OsmFixture::Straight(100, 0, y); };
  // Left bound stored against the driving direction (+x).
  const std::int64_t inverted_left = osm.Lanelet(osm.Way(backward(3.75), "road_border"),
                                                 osm.Way(forward(0), "line_thin", "solid"));
  // Right bound stored against the driving direction.
  const std::int64_t inverted_right = osm.Lanelet(osm.Way(forward(13.75), "road_border"),
                                                  osm.Way(backward(10), "line_thin", "solid"));
  // Both stored against it: still driven in +x because the left bound lies at larger y.
  const std::int64_t both = osm.Lanelet(osm.Way(backward(23.75), "road_border"),
                                        osm.Way(backward(20), "line_thin", "solid"));
  // Both stored in +x, but the left bound lies at smaller y: the lanelet is driven in -x.
  const std::int64_t opposite = osm.Lanelet(osm.Way(forward(30), "road_border"),
                                            osm.Way(forward(33.75), "line_thin", "solid"));
  const Lanelet2Map map = ParseLanelet2Map(osm.Text(), "inverted.osm", osm.origin());

  const auto expect_direction = [&map](std::int64_t id, bool left_inverted, bool right_inverted,
                                       double start_x, double end_x) {
    SCOPED_TRACE("lanelet " + std::to_string(id));
    const MapLanelet& lanelet = map.lanelet(id);
    EXPECT_EQ(lanelet.left_inverted, left_inverted);
    EXPECT_EQ(lanelet.right_inverted, right_inverted);
    const std::vector<Vec2> left = map.LeftBound(id);
    const std::vector<Vec2> right = map.RightBound(id);
    EXPECT_NEAR(left.front().x(), start_x, 1e-4);
    EXPECT_NEAR(left.back().x(), end_x, 1e-4);
    EXPECT_NEAR(right.front().x(), start_x, 1e-4);
    EXPECT_NEAR(right.back().x(), end_x, 1e-4);
    // Left of the driving direction: cross(direction, left - right) > 0.
    const Vec2 direction = left.back() - left.front();
    const Vec2 across = left.front() - right.front();
    EXPECT_GT(direction.x() * across.y() - direction.y() * across.x(), 0.0);
    EXPECT_EQ(lanelet.left_nodes.front(), map.ways.at(lanelet.left_way).node_ids.at(
                                              left_inverted ? left.size() - 1 : 0));
  };
  expect_direction(inverted_left, true, false, 0, 100);
  expect_direction(inverted_right, false, true, 0, 100);
  expect_direction(both, true, true, 0, 100);
  expect_direction(opposite, true, true, 100, 0);  // both run against -x
}

TEST(Lanelet2MapBadInputTest, MalformedXmlNamesFileAndLine) {
  const std::string message = LoadErrorOf(
      "malformed.osm",
      "<?xml version='1.0'?>\n<osm version='0.6'>\n  <node id='1' lat='50.8' lon='6.1'>\n"
      "</osm>\n");
  EXPECT_THAT(message, AllOf(HasSubstr("malformed.osm:4:"), HasSubstr("malformed XML")));
}

TEST(Lanelet2MapBadInputTest, MissingFileAndWrongRoot) {
  const std::string missing = ::testing::TempDir() + "does_not_exist.osm";
  EXPECT_THAT(MapErrorMessage([&] { LoadLanelet2Map(missing, {}); }),
              AllOf(HasSubstr(missing), HasSubstr("cannot open")));
  EXPECT_THAT(LoadErrorOf("not_osm.osm", "<gpx><wpt/></gpx>"),
              AllOf(HasSubstr("not_osm.osm"), HasSubstr("no <osm> root")));
}

TEST(Lanelet2MapBadInputTest, EmptyMap) {
  OsmFixture osm;
  osm.Line(0, 50, 0, "line_thin", "solid");
  osm.RawRelation(
      "  <relation id='@ID@'>\n    <tag k='type' v='regulatory_element' />\n  </relation>\n");
  EXPECT_THAT(LoadErrorOf("empty.osm", osm.Text()),
              AllOf(HasSubstr("empty.osm"), HasSubstr("empty map"), HasSubstr("no lanelets")));
  EXPECT_THAT(LoadErrorOf("no_elements.osm", "<osm version='0.6'/>"),
              AllOf(HasSubstr("no_elements.osm"), HasSubstr("no lanelets")));
}

TEST(Lanelet2MapBadInputTest, RelationNamesMissingWay) {
  OsmFixture osm;
  const std::int64_t left = osm.Line(0, 50, 3.75, "road_border");
  osm.Line(0, 50, 0, "line_thin", "solid");
  osm.Lanelet(left, 77);
  EXPECT_THAT(LoadErrorOf("missing_way.osm", osm.Text()),
              AllOf(HasSubstr("missing_way.osm:"), HasSubstr("lanelet relation 1"),
                    HasSubstr("missing way 77"), HasSubstr("right")));
}

TEST(Lanelet2MapBadInputTest, WayNamesMissingNode) {
  OsmFixture osm;
  const std::int64_t left = osm.Line(0, 50, 3.75, "road_border");
  const std::int64_t a = osm.NodeAt({0, 0});
  const std::int64_t broken = osm.WayOfNodes({a, 999}, "line_thin", "solid");
  osm.Lanelet(left, broken);
  EXPECT_THAT(LoadErrorOf("missing_node.osm", osm.Text()),
              AllOf(HasSubstr("missing_node.osm:"), HasSubstr("way " + std::to_string(broken)),
                    HasSubstr("missing node 999")));
}

TEST(Lanelet2MapBadInputTest, BoundWithFewerThanTwoPoints) {
  OsmFixture osm;
  const std::int64_t left = osm.Line(0, 50, 3.75, "road_border");
  const std::int64_t a = osm.NodeAt({0, 0});
  const std::int64_t single = osm.WayOfNodes({a}, "line_thin", "solid");
  osm.Lanelet(single, left);
  EXPECT_THAT(LoadErrorOf("one_point.osm", osm.Text()),
              AllOf(HasSubstr("one_point.osm:"), HasSubstr("lanelet relation 1"),
                    HasSubstr("left bound way " + std::to_string(single)),
                    HasSubstr("1 point(s)")));
  OsmFixture osm2;
  const std::int64_t left2 = osm2.Line(0, 50, 3.75, "road_border");
  const std::int64_t b = osm2.NodeAt({0, 0});
  const std::int64_t repeated2 = osm2.WayOfNodes({b, b}, "line_thin", "solid");
  osm2.Lanelet(left2, repeated2);
  EXPECT_THAT(LoadErrorOf("repeated_point.osm", osm2.Text()),
              AllOf(HasSubstr("right bound way " + std::to_string(repeated2)),
                    HasSubstr("1 point(s)")));
}

TEST(Lanelet2MapBadInputTest, LaneletWithoutExactlyOneBoundPerRole) {
  const std::string nodes =
      "<osm version='0.6'>\n"
      "  <node id='1' lat='50.8' lon='6.1' />\n  <node id='2' lat='50.8' lon='6.101' />\n"
      "  <way id='1'><nd ref='1' /><nd ref='2' /></way>\n";
  EXPECT_THAT(LoadErrorOf("no_right.osm",
                          nodes + "  <relation id='4'><member type='way' ref='1' role='left' />"
                                  "<tag k='type' v='lanelet' /></relation>\n</osm>\n"),
              AllOf(HasSubstr("no_right.osm:5"), HasSubstr("lanelet relation 4"),
                    HasSubstr("0 members with role 'right'")));
  EXPECT_THAT(
      LoadErrorOf("node_bound.osm",
                  nodes + "  <relation id='4'><member type='node' ref='1' role='left' />"
                          "<member type='way' ref='1' role='right' />"
                          "<tag k='type' v='lanelet' /></relation>\n</osm>\n"),
      AllOf(HasSubstr("lanelet relation 4"), HasSubstr("left bound member is a 'node'")));
}

TEST(Lanelet2MapBadInputTest, BadNodesAndDuplicateIds) {
  EXPECT_THAT(LoadErrorOf("bad_lat.osm",
                          "<osm>\n  <node id='5' lat='north' lon='6.1' />\n</osm>\n"),
              AllOf(HasSubstr("bad_lat.osm:2"), HasSubstr("node 5"), HasSubstr("invalid lat")));
  EXPECT_THAT(LoadErrorOf("no_lon.osm", "<osm>\n  <node id='5' lat='50.8' />\n</osm>\n"),
              AllOf(HasSubstr("node 5"), HasSubstr("invalid lon")));
  EXPECT_THAT(LoadErrorOf("bad_id.osm", "<osm>\n  <node id='x5' lat='50.8' lon='6.1' />\n</osm>\n"),
              AllOf(HasSubstr("bad_id.osm:2"), HasSubstr("node has a missing or invalid id")));
  EXPECT_THAT(LoadErrorOf("dup.osm",
                          "<osm>\n  <node id='5' lat='50.8' lon='6.1' />\n"
                          "  <node id='5' lat='50.8' lon='6.2' />\n</osm>\n"),
              AllOf(HasSubstr("dup.osm:3"), HasSubstr("duplicate node id 5")));
  EXPECT_THAT(LoadErrorOf("south.osm", "<osm>\n  <node id='7' lat='-33.9' lon='6.1' />\n</osm>\n"),
              AllOf(HasSubstr("south.osm:2"), HasSubstr("node 7")));
}

}  // namespace
}  // namespace merge
