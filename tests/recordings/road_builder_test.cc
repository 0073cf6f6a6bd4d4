#include "recordings/lanelet2/road_builder.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "tests/recordings/osm_fixture.h"

namespace merge {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::OsmFixture;

constexpr double kLaneWidth = 3.75;

std::vector<std::int64_t> LaneletIds(const Lane& lane) {
  std::vector<std::int64_t> ids;
  for (const LaneletSpan& span : lane.lanelets()) ids.push_back(span.lanelet_id);
  return ids;
}

// The width is 3.75 m within 1 cm every metre over [from, to].
void ExpectWidth(const Lane& lane, double from, double to, double width = kLaneWidth) {
  for (double p = from; p <= to + 1e-9; p += 1.0) {
    ASSERT_NEAR(lane.Width(p), width, 0.01) << "lane " << lane.index() << " at p = " << p;
  }
}

void ExpectInterval(const NeighborInterval& interval, Side side, int neighbor, double from,
                    double to, bool allowed) {
  EXPECT_EQ(interval.side, side);
  EXPECT_EQ(interval.neighbor, neighbor);
  EXPECT_NEAR(interval.from_p, from, 0.01);
  EXPECT_NEAR(interval.to_p, to, 0.01);
  EXPECT_EQ(interval.change_allowed, allowed);
}

// A straight two-lane carriageway along +x, three 100 m lanelets per lane: right lane
// y in [-3.75, 0] (lanelets 1..3), left lane y in [0, 3.75] (lanelets 4..6). The shared line is
// solid on [0, 100], dashed on [100, 200] and solid_dashed in driving direction on [200, 300]
// (crossable right -> left only). With `invert_ways`, some ways are stored against the driving
// direction: the shared line on [200, 300] (then tagged dashed_solid, the same marking seen from
// the other end), the left lane's outer border on [100, 200] and the right lane's outer line on
// [0, 100].
std::string TwoLaneRoad(OsmFixture* osm, bool invert_ways) {
  const auto way = [&](double x0, double x1, double y, const std::string& type,
                       const std::string& subtype, bool inverted) {
    return inverted ? osm->Line(x1, x0, y, type, subtype) : osm->Line(x0, x1, y, type, subtype);
  };
  std::vector<std::int64_t> outer_right, centre, outer_left;
  const char* centre_subtype[] = {"solid", "dashed", invert_ways ? "dashed_solid" : "solid_dashed"};
  for (int k = 0; k < 3; ++k) {
    const double x0 = 100.0 * k;
    const double x1 = x0 + 100.0;
    outer_right.push_back(way(x0, x1, -kLaneWidth, "line_thin", "solid", invert_ways && k == 0));
    centre.push_back(way(x0, x1, 0.0, "line_thin", centre_subtype[k], invert_ways && k == 2));
    outer_left.push_back(way(x0, x1, kLaneWidth, "road_border", "", invert_ways && k == 1));
  }
  auto right_tags = OsmFixture::HighwayTags();
  right_tags["speed_limit"] = "130";
  for (int k = 0; k < 3; ++k) osm->Lanelet(centre[k], outer_right[k], right_tags);
  // Left lane: only its middle lanelet (5) carries a speed limit.
  auto limited = OsmFixture::HighwayTags();
  limited["speed_limit"] = "120 km/h";
  for (int k = 0; k < 3; ++k) {
    osm->Lanelet(outer_left[k], centre[k], k == 1 ? limited : OsmFixture::HighwayTags());
  }
  return osm->Write(invert_ways ? "two_lane_inverted.osm" : "two_lane.osm");
}

class TwoLaneRoadTest : public ::testing::TestWithParam<bool> {};

TEST_P(TwoLaneRoadTest, LanesNeighboursAndChangeRules) {
  OsmFixture osm;
  const std::string path = TwoLaneRoad(&osm, GetParam());
  const LoadedRoad loaded = LoadRoad(path, osm.origin().x, osm.origin().y);
  const Road& road = loaded.road;

  const LaneletGraph graph = BuildLaneletGraph(loaded.map);
  EXPECT_THAT(graph.successors.at(1), ElementsAre(2));
  EXPECT_THAT(graph.successors.at(2), ElementsAre(3));
  EXPECT_TRUE(graph.successors.at(3).empty());
  EXPECT_THAT(graph.predecessors.at(5), ElementsAre(4));
  EXPECT_THAT(graph.left.at(1), ElementsAre(4));
  EXPECT_THAT(graph.right.at(6), ElementsAre(3));
  EXPECT_TRUE(graph.right.at(1).empty());
  EXPECT_TRUE(graph.left.at(4).empty());

  ASSERT_EQ(road.num_lanes(), 2);
  EXPECT_THAT(LaneletIds(road.lane(0)), ElementsAre(1, 2, 3));
  EXPECT_THAT(LaneletIds(road.lane(1)), ElementsAre(4, 5, 6));
  for (int lane = 0; lane < 2; ++lane) {
    SCOPED_TRACE("lane " + std::to_string(lane));
    EXPECT_NEAR(road.lane(lane).length(), 300.0, 0.01);
    ExpectWidth(road.lane(lane), 0.0, 300.0);
    const auto& spans = road.lane(lane).lanelets();
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(spans[k].from_p, 100.0 * k, 0.01);
      EXPECT_NEAR(spans[k].to_p, 100.0 * (k + 1), 0.01);
    }
    EXPECT_TRUE(road.attributes(lane).ends);
    EXPECT_FALSE(road.attributes(lane).is_onramp);
    EXPECT_FALSE(road.attributes(lane).is_shoulder);
  }
  // Driving direction +x, the right lane at y = -1.875.
  EXPECT_NEAR((road.lane(0).Position(150.0) - Vec2(150.0, -1.875)).norm(), 0.0, 0.01);
  EXPECT_NEAR((road.lane(1).Position(0.0) - Vec2(0.0, 1.875)).norm(), 0.0, 0.01);
  EXPECT_NEAR(road.attributes(0).speed_limit_mps, 130.0 / 3.6, 1e-9);
  EXPECT_NEAR(road.attributes(1).speed_limit_mps, 120.0 / 3.6, 1e-9);  // only lanelet 5 tagged

  // Right lane: left neighbour everywhere; solid then dashed, solid_dashed allows right -> left.
  ASSERT_EQ(road.neighbors(0).size(), 2u);
  ExpectInterval(road.neighbors(0)[0], Side::kLeft, 1, 0.0, 100.0, false);
  ExpectInterval(road.neighbors(0)[1], Side::kLeft, 1, 100.0, 300.0, true);
  // Left lane: right neighbour everywhere; only the dashed part allows left -> right.
  ASSERT_EQ(road.neighbors(1).size(), 3u);
  ExpectInterval(road.neighbors(1)[0], Side::kRight, 0, 0.0, 100.0, false);
  ExpectInterval(road.neighbors(1)[1], Side::kRight, 0, 100.0, 200.0, true);
  ExpectInterval(road.neighbors(1)[2], Side::kRight, 0, 200.0, 300.0, false);
  EXPECT_EQ(road.ChangeTargetAt(0, Side::kLeft, 250.0), 1);
  EXPECT_EQ(road.ChangeTargetAt(1, Side::kRight, 250.0), std::nullopt);
  EXPECT_EQ(road.LaneOfLanelet(5), 1);
}

INSTANTIATE_TEST_SUITE_P(StoredDirections, TwoLaneRoadTest, ::testing::Bool(),
                         [](const auto& info) {
                           return info.param ? "SomeWaysInverted" : "AllForward";
                         });

// Main carriageway as above (all dashed) plus an on-ramp joining at x = 100: ramp lanelet 7,
// acceleration lanelet 8 on [100, 200] and taper lanelet 9 on [200, 300] (parallel to 250, then
// converging to a point at x = 300). The acceleration lane shares the main right lane's outer
// line, dashed from x = 100.
TEST(RoadBuilderTest, MergeLaneEndsWithDashedBoundary) {
  OsmFixture osm;
  std::vector<std::int64_t> outer_right, centre, outer_left;
  for (int k = 0; k < 3; ++k) {
    const double x0 = 100.0 * k, x1 = x0 + 100.0;
    outer_right.push_back(osm.Line(x0, x1, -kLaneWidth, "line_thin", k == 0 ? "solid" : "dashed"));
    centre.push_back(osm.Line(x0, x1, 0.0, "line_thin", "dashed"));
    outer_left.push_back(osm.Line(x0, x1, kLaneWidth, "road_border"));
  }
  for (int k = 0; k < 3; ++k) osm.Lanelet(centre[k], outer_right[k]);  // 1..3
  for (int k = 0; k < 3; ++k) osm.Lanelet(outer_left[k], centre[k]);   // 4..6
  // Ramp: a polyline coming in from the south-west, its left edge meeting the main road at
  // (100, -3.75) with the right edge 3.75 m further out.
  const std::vector<Vec2> ramp_left = {{0, -15.75}, {40, -9.75}, {70, -5.75}, {100, -3.75}};
  std::vector<Vec2> ramp_right;
  for (const Vec2& point : ramp_left) ramp_right.push_back(point - Vec2(0, kLaneWidth));
  auto ramp_tags = OsmFixture::HighwayTags();
  ramp_tags["onramp"] = "yes";
  const std::int64_t ramp = osm.Lanelet(osm.Way(ramp_left, "road_border"),
                                        osm.Way(ramp_right, "road_border"), ramp_tags);
  const std::int64_t parallel =
      osm.Lanelet(outer_right[1], osm.Line(100, 200, -2 * kLaneWidth, "road_border"));
  std::vector<Vec2> taper_right = OsmFixture::Straight(200, 250, -2 * kLaneWidth);
  for (double x = 260; x <= 300; x += 10) {
    taper_right.emplace_back(x, -2 * kLaneWidth + kLaneWidth * (x - 250) / 50);
  }
  const std::int64_t taper = osm.Lanelet(outer_right[2], osm.Way(taper_right, "road_border"));
  ASSERT_EQ(ramp, 7);
  ASSERT_EQ(parallel, 8);
  ASSERT_EQ(taper, 9);
  const std::string path = osm.Write("merge_lane.osm");

  const LoadedRoad loaded = LoadRoad(path, osm.origin().x, osm.origin().y);
  const Road& road = loaded.road;
  // The taper's two bounds end in the same node.
  EXPECT_EQ(loaded.map.lanelet(taper).left_nodes.back(),
            loaded.map.lanelet(taper).right_nodes.back());
  ASSERT_EQ(road.num_lanes(), 3);
  EXPECT_THAT(LaneletIds(road.lane(0)), ElementsAre(1, 2, 3));
  EXPECT_THAT(LaneletIds(road.lane(1)), ElementsAre(4, 5, 6));
  EXPECT_THAT(LaneletIds(road.lane(2)), ElementsAre(7, 8, 9));

  const Lane& merge_lane = road.lane(2);
  const LaneletSpan& parallel_span = merge_lane.lanelets()[1];
  const double ramp_length = parallel_span.from_p;
  EXPECT_GT(ramp_length, 100.0);  // the ramp is longer than its 100 m extent in x
  EXPECT_NEAR(merge_lane.length(), ramp_length + 200.0, 0.05);
  EXPECT_TRUE(road.attributes(2).ends);
  EXPECT_TRUE(road.attributes(2).is_onramp);  // tagged on the ramp lanelet only
  EXPECT_FALSE(road.attributes(0).is_onramp);
  ExpectWidth(merge_lane, ramp_length + 10.0, ramp_length + 130.0);  // kinks at x = 100, 250
  EXPECT_NEAR(merge_lane.Width(ramp_length + 175.0), kLaneWidth / 2, 0.05);  // half-way down
  EXPECT_LT(merge_lane.Width(merge_lane.length()), 0.01);                     // taper end

  // Acceleration lane: the main right lane on its left from the gore to the taper's end.
  ASSERT_EQ(road.neighbors(2).size(), 1u);
  ExpectInterval(road.neighbors(2)[0], Side::kLeft, 0, ramp_length, merge_lane.length(), true);
  // Main right lane: lane 1 on its left all along, the acceleration lane on its right from 100.
  ASSERT_EQ(road.neighbors(0).size(), 2u);
  ExpectInterval(road.neighbors(0)[0], Side::kLeft, 1, 0.0, 300.0, true);
  ExpectInterval(road.neighbors(0)[1], Side::kRight, 2, 100.0, 300.0, true);
  EXPECT_EQ(road.ChangeTargetAt(0, Side::kRight, 50.0), std::nullopt);
  EXPECT_EQ(road.ChangeTargetAt(2, Side::kLeft, ramp_length + 120.0), 0);
  // The neighbour's p maps onto the same ground point: acceleration lane p -> main lane p.
  const LanePoint on_main = road.MapToLane(2, ramp_length + 50.0, 0.0, 0);
  EXPECT_NEAR(on_main.p, 150.0, 0.05);
  EXPECT_NEAR(on_main.d, -kLaneWidth, 0.01);
}

// A split (lanelet 1 continues as 2 straight on or 3 diverging) and a merge (4 straight and 5
// converging both continue as 6): lanes end at both points.
TEST(RoadBuilderTest, SplitAndMergePointsEndLanes) {
  OsmFixture osm;
  // Split: 1 on [0, 100], 2 straight on [100, 200], 3 bending to the right from (100, *).
  const std::int64_t a = osm.Lanelet(osm.Line(0, 100, 0, "line_thin", "solid"),
                                     osm.Line(0, 100, -kLaneWidth, "line_thin", "solid"));
  const std::int64_t b = osm.Lanelet(osm.Line(100, 200, 0, "line_thin", "solid"),
                                     osm.Line(100, 200, -kLaneWidth, "line_thin", "solid"));
  const std::vector<Vec2> exit_left = {{100, 0}, {125, -1}, {150, -4}, {175, -9}, {200, -16}};
  std::vector<Vec2> exit_right;
  for (const Vec2& point : exit_left) exit_right.push_back(point - Vec2(0, kLaneWidth));
  const std::int64_t c =
      osm.Lanelet(osm.Way(exit_left, "road_border"), osm.Way(exit_right, "road_border"));
  // Merge: 4 straight on [0, 100] and 5 converging from below, both into 6 on [100, 200].
  const double y = 40.0;
  const std::int64_t d = osm.Lanelet(osm.Line(0, 100, y + kLaneWidth, "line_thin", "solid"),
                                     osm.Line(0, 100, y, "line_thin", "solid"));
  const std::vector<Vec2> join_left = {{0, y - 12}, {50, y - 1}, {100, y + kLaneWidth}};
  const std::vector<Vec2> join_right = {
      {0, y - 12 - kLaneWidth}, {50, y - 1 - kLaneWidth}, {100, y}};
  const std::int64_t e =
      osm.Lanelet(osm.Way(join_left, "road_border"), osm.Way(join_right, "road_border"));
  const std::int64_t f = osm.Lanelet(osm.Line(100, 200, y + kLaneWidth, "line_thin", "solid"),
                                     osm.Line(100, 200, y, "line_thin", "solid"));
  // A plain continuation for contrast: 7 -> 8 forms one lane.
  const std::int64_t g = osm.Lanelet(osm.Line(0, 50, 80 + kLaneWidth, "road_border"),
                                     osm.Line(0, 50, 80, "road_border"));
  const std::int64_t h = osm.Lanelet(osm.Line(50, 120, 80 + kLaneWidth, "road_border"),
                                     osm.Line(50, 120, 80, "road_border"));
  const Lanelet2Map map = ParseLanelet2Map(osm.Text(), "split_merge.osm", osm.origin());

  const LaneletGraph graph = BuildLaneletGraph(map);
  EXPECT_THAT(graph.successors.at(a), ElementsAre(b, c));
  EXPECT_THAT(graph.predecessors.at(f), ElementsAre(d, e));
  EXPECT_THAT(graph.successors.at(d), ElementsAre(f));
  EXPECT_THAT(graph.successors.at(g), ElementsAre(h));

  const auto chains = BuildLaneChains(map, graph);
  EXPECT_THAT(chains, ElementsAre(ElementsAre(a), ElementsAre(b), ElementsAre(c), ElementsAre(d),
                                  ElementsAre(e), ElementsAre(f), ElementsAre(g, h)));

  const Road road = BuildRoad(map);
  ASSERT_EQ(road.num_lanes(), 7);
  const std::vector<bool> ends = {false, true, true, false, false, true, true};
  for (int lane = 0; lane < road.num_lanes(); ++lane) {
    EXPECT_EQ(road.attributes(lane).ends, ends[lane]) << "lane " << lane;
    EXPECT_TRUE(road.neighbors(lane).empty());  // no shared side bounds in this map
  }
  EXPECT_NEAR(road.lane(6).length(), 120.0, 0.01);
  ExpectWidth(road.lane(6), 0.0, 120.0);
}

// A closed ring of four lanelets: every lanelet continues into the next, so the lane is cut at
// its smallest id and does not end.
TEST(RoadBuilderTest, RingIsOneLaneCutAtSmallestId) {
  OsmFixture osm;
  const std::vector<Vec2> outer = {{0, 0}, {100, 0}, {100, 100}, {0, 100}};
  const std::vector<Vec2> inner = {{10, 10}, {90, 10}, {90, 90}, {10, 90}};
  osm.SetNextIds(1, 1, 10);
  std::vector<std::int64_t> ids;
  for (int k = 0; k < 4; ++k) {
    // Counter-clockwise travel: the inner edge is on the left.
    const std::int64_t id = 10 + (k + 2) % 4;  // ids 12, 13, 10, 11 around the ring
    ids.push_back(osm.Lanelet(osm.Way({inner[k], inner[(k + 1) % 4]}, "line_thin", "solid"),
                              osm.Way({outer[k], outer[(k + 1) % 4]}, "road_border"),
                              OsmFixture::HighwayTags(), id));
  }
  const Lanelet2Map map = ParseLanelet2Map(osm.Text(), "ring.osm", osm.origin());
  const auto chains = BuildLaneChains(map, BuildLaneletGraph(map));
  EXPECT_THAT(chains, ElementsAre(ElementsAre(10, 11, 12, 13)));
  const Road road = BuildRoad(map);
  EXPECT_FALSE(road.attributes(0).ends);
}

// lanelet2's lane-change rule for the shared bound of two parallel lanes, from each side, with
// the bound stored in driving direction.
struct ChangeCase {
  std::string type;
  std::string subtype;
  std::map<std::string, std::string> tags;  // lane_change overrides, in stored direction
  bool right_to_left;                       // from the right lane into the left lane
  bool left_to_right;
};

void PrintTo(const ChangeCase& test, std::ostream* os) {
  *os << test.type << "/" << test.subtype;
  for (const auto& [key, value] : test.tags) *os << " " << key << "=" << value;
}

class LaneChangeRuleTest : public ::testing::TestWithParam<ChangeCase> {};

TEST_P(LaneChangeRuleTest, SharedBoundary) {
  const ChangeCase& test = GetParam();
  for (const bool stored_inverted : {false, true}) {
    SCOPED_TRACE(stored_inverted ? "shared way stored backwards" : "shared way stored forwards");
    // Storing the way backwards with the mirrored marking (dashed_solid <-> solid_dashed,
    // lane_change:left <-> lane_change:right) describes the same physical line.
    std::string subtype = test.subtype;
    std::string extra;
    if (stored_inverted && subtype == "dashed_solid") {
      subtype = "solid_dashed";
    } else if (stored_inverted && subtype == "solid_dashed") {
      subtype = "dashed_solid";
    }
    for (const auto& [stored_key, value] : test.tags) {
      std::string key = stored_key;
      if (stored_inverted && key == "lane_change:left") {
        key = "lane_change:right";
      } else if (stored_inverted && key == "lane_change:right") {
        key = "lane_change:left";
      }
      extra += OsmFixture::Tag(key, value);
    }
    OsmFixture osm;
    std::vector<Vec2> points = OsmFixture::Straight(0, 60, 0);
    if (stored_inverted) std::reverse(points.begin(), points.end());
    const std::int64_t shared = osm.Way(points, test.type, subtype, extra);
    const std::int64_t right_lane =
        osm.Lanelet(shared, osm.Line(0, 60, -kLaneWidth, "line_thin", "solid"));
    const std::int64_t left_lane = osm.Lanelet(osm.Line(0, 60, kLaneWidth, "road_border"), shared);
    const Lanelet2Map map = ParseLanelet2Map(osm.Text(), "change.osm", osm.origin());
    EXPECT_EQ(map.lanelet(right_lane).left_inverted, stored_inverted);
    EXPECT_EQ(LaneChangeAllowed(map, right_lane, Side::kLeft), test.right_to_left);
    EXPECT_EQ(LaneChangeAllowed(map, left_lane, Side::kRight), test.left_to_right);
    EXPECT_FALSE(LaneChangeAllowed(map, right_lane, Side::kRight));  // solid outer line
    EXPECT_FALSE(LaneChangeAllowed(map, left_lane, Side::kLeft));    // road border
    const Road road = BuildRoad(map);
    ASSERT_EQ(road.neighbors(0).size(), 1u);
    EXPECT_EQ(road.neighbors(0)[0].change_allowed, test.right_to_left);
    ASSERT_EQ(road.neighbors(1).size(), 1u);
    EXPECT_EQ(road.neighbors(1)[0].change_allowed, test.left_to_right);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Markings, LaneChangeRuleTest,
    ::testing::Values(ChangeCase{"line_thin", "dashed", {}, true, true},
                      ChangeCase{"line_thick", "dashed", {}, true, true},
                      ChangeCase{"line_thin", "solid", {}, false, false},
                      ChangeCase{"line_thin", "solid_solid", {}, false, false},
                      ChangeCase{"line_thin", "dashed_solid", {}, false, true},
                      ChangeCase{"line_thick", "solid_dashed", {}, true, false},
                      ChangeCase{"virtual", "", {}, true, true},
                      ChangeCase{"road_border", "", {}, false, false},
                      ChangeCase{"curbstone", "high", {}, false, false},
                      ChangeCase{"line_thin", "solid", {{"lane_change", "yes"}}, true, true},
                      ChangeCase{"line_thin", "dashed", {{"lane_change", "no"}}, false, false},
                      ChangeCase{"line_thin",
                                 "solid",
                                 {{"lane_change:left", "yes"}, {"lane_change:right", "no"}},
                                 true,
                                 false}),
    [](const auto& info) {
      std::string name = info.param.type + "_" + info.param.subtype;
      for (const auto& [key, value] : info.param.tags) name += "_" + key + "_" + value;
      for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      }
      return name;
    });

TEST(RoadBuilderTest, ShoulderAttributeAndBadSpeedLimit) {
  OsmFixture osm;
  const std::int64_t centre = osm.Line(0, 80, 0, "line_thick", "solid");
  osm.Lanelet(osm.Line(0, 80, kLaneWidth, "road_border"), centre);
  auto shoulder_tags = OsmFixture::HighwayTags();
  shoulder_tags["subtype"] = "emergency_lane";
  osm.Lanelet(centre, osm.Line(0, 80, -2.5, "road_border"), shoulder_tags);
  const Road road = BuildRoad(ParseLanelet2Map(osm.Text(), "shoulder.osm", osm.origin()));
  ASSERT_EQ(road.num_lanes(), 2);
  EXPECT_FALSE(road.attributes(0).is_shoulder);
  EXPECT_TRUE(road.attributes(1).is_shoulder);
  // No speed_limit tag: no limit (never 0), and untagged.
  EXPECT_EQ(road.attributes(0).speed_limit_mps, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(road.attributes(0).speed_limit_tagged);
  ExpectWidth(road.lane(1), 0.0, 80.0, 2.5);
  ASSERT_EQ(road.neighbors(1).size(), 1u);
  ExpectInterval(road.neighbors(1)[0], Side::kLeft, 0, 0.0, 80.0, false);

  OsmFixture bad;
  auto tags = OsmFixture::HighwayTags();
  tags["speed_limit"] = "very fast";
  bad.Lanelet(bad.Line(0, 50, kLaneWidth, "road_border"), bad.Line(0, 50, 0, "road_border"), tags);
  const std::string path = bad.Write("bad_speed.osm");
  try {
    LoadRoad(path, bad.origin().x, bad.origin().y);
    ADD_FAILURE() << "expected MapError";
  } catch (const MapError& error) {
    EXPECT_THAT(std::string(error.what()),
                AllOf(HasSubstr(path), HasSubstr("lanelet relation 1"), HasSubstr("very fast")));
  }
}

// The same map read with a different recording origin is the same road, shifted.
TEST(RoadBuilderTest, OriginShiftsTheLocalFrame) {
  OsmFixture osm;
  const std::string path = TwoLaneRoad(&osm, false);
  const LoadedRoad a = LoadRoad(path, osm.origin().x, osm.origin().y);
  const LoadedRoad b = LoadRoad(path, osm.origin().x + 100.0, osm.origin().y - 50.0);
  for (double p : {0.0, 120.0, 300.0}) {
    EXPECT_NEAR((a.road.lane(0).Position(p) - b.road.lane(0).Position(p) - Vec2(100.0, -50.0))
                    .norm(),
                0.0, 1e-3);
  }
}

}  // namespace
}  // namespace merge

namespace merge {
namespace {

// Mean of w(p) over a lane [m].
double MeanLaneWidth(const Lane& lane) {
  double sum = 0.0;
  const int steps = 200;
  for (int k = 0; k <= steps; ++k) sum += lane.Width(lane.length() * k / steps);
  return sum / (steps + 1);
}

// What real ExiD lanelet2 maps hold (they cannot be shipped, so this fixture uses every fact
// known of them): lanelet tags type, subtype, region, location, speed_limit ("100 km/h" or
// "none"), one_way, onramp, offramp, interchange (yes/no); node, way and relation ids that
// overlap; an exit ramp and an interchange connector beside the entry; a lane that is a taper over
// its whole length (its own lane: its bounds start at nodes of their own, as in the real maps);
// tags the reader does not know.
TEST(RealExidMapTest, LoadsWithEveryKnownTag) {
  testing::OsmFixture osm;
  auto tags = [](const std::string& speed, const std::string& onramp, const std::string& offramp,
                 const std::string& interchange) {
    return std::map<std::string, std::string>{
        {"subtype", "highway"}, {"region", "de"},          {"location", "nonurban"},
        {"one_way", "yes"},     {"speed_limit", speed},    {"onramp", onramp},
        {"offramp", offramp},   {"interchange", interchange}, {"participant:vehicle", "yes"}};
  };
  // Main road: two lanes over x 0..400 (no limit) and 400..700 (100 km/h).
  const std::int64_t top1 = osm.Line(0, 400, 2 * kLaneWidth, "road_border");
  const std::int64_t mid1 = osm.Line(0, 400, kLaneWidth, "line_thin", "dashed");
  const std::int64_t bottom1 = osm.Line(0, 400, 0, "line_thin", "dashed");
  const std::int64_t top2 = osm.Line(400, 700, 2 * kLaneWidth, "road_border");
  const std::int64_t mid2 = osm.Line(400, 700, kLaneWidth, "line_thin", "dashed");
  const std::int64_t bottom2 = osm.Line(400, 700, 0, "road_border");
  osm.Lanelet(top1, mid1, tags("none", "no", "no", "no"));
  const std::int64_t right1 = osm.Lanelet(mid1, bottom1, tags("none", "no", "no", "no"));
  osm.Lanelet(top2, mid2, tags("100 km/h", "no", "no", "no"));
  osm.Lanelet(mid2, bottom2, tags("100 km/h", "no", "no", "no"));
  // The entry's acceleration lane beside the right lane over x 100..300, then a taper lane of
  // its own over 300..360 (3.0 m narrowing to 0: mean width 1.5 m).
  const std::int64_t accel =
      osm.Lanelet(osm.Way(OsmFixture::Straight(100, 300, 0), "line_thin", "dashed"),
                  osm.Line(100, 300, -kLaneWidth, "road_border"), tags("none", "yes", "no", "no"));
  const std::int64_t taper_left = osm.WayOfNodes(
      {osm.NodeAt({300.0, 0.0005}), osm.NodeAt({330.0, 0.0005}), osm.NodeAt({360.0, 0.0})},
      "line_thin", "dashed");
  const std::int64_t taper = osm.Lanelet(
      taper_left,
      osm.WayOfNodes(
          {osm.NodeAt({300.0, -3.0}), osm.NodeAt({330.0, -1.5}), osm.NodeAt({360.0, 0.0})},
          "road_border"),
      tags("none", "yes", "no", "no"));
  // An exit ramp beside the main road downstream and an interchange connector beside the entry.
  const std::int64_t exit = osm.Lanelet(osm.Line(450, 650, -2.0, "road_border"),
                                        osm.Line(450, 650, -5.75, "road_border"),
                                        tags("80", "no", "yes", "no"));
  const std::int64_t connector = osm.Lanelet(osm.Line(50, 250, -20.0, "road_border"),
                                             osm.Line(50, 250, -23.75, "road_border"),
                                             tags("60 km/h", "no", "no", "yes"));
  const std::string path = osm.Write("real_exid_like.osm");
  const LoadedRoad loaded = LoadRoad(path, osm.origin().x, osm.origin().y);
  const Road& road = loaded.road;

  // Ids overlap across element types, as in the real maps.
  EXPECT_TRUE(loaded.map.nodes.count(right1) && loaded.map.ways.count(right1));
  // Unknown tags are kept; known ones parsed.
  const MapLanelet& accel_lanelet = loaded.map.lanelet(accel);
  EXPECT_EQ(TagOr(accel_lanelet.tags, "participant:vehicle"), "yes");
  EXPECT_TRUE(accel_lanelet.onramp);
  EXPECT_FALSE(accel_lanelet.offramp);
  EXPECT_EQ(accel_lanelet.speed_limit_mps, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(loaded.map.lanelet(exit).offramp);
  EXPECT_TRUE(loaded.map.lanelet(connector).interchange);

  const int right_lane = *road.LaneOfLanelet(right1);
  // "none" on one lanelet and 100 km/h on the next: the lane's limit is 100 km/h, never 0.
  EXPECT_NEAR(road.attributes(right_lane).speed_limit_mps, 100.0 / 3.6, 1e-9);
  const int accel_lane = *road.LaneOfLanelet(accel);
  EXPECT_TRUE(road.attributes(accel_lane).is_onramp);
  EXPECT_TRUE(road.attributes(accel_lane).speed_limit_tagged);
  EXPECT_EQ(road.attributes(accel_lane).speed_limit_mps, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(road.attributes(*road.LaneOfLanelet(exit)).is_offramp);
  EXPECT_TRUE(road.attributes(*road.LaneOfLanelet(connector)).is_interchange);
  EXPECT_NEAR(road.attributes(*road.LaneOfLanelet(connector)).speed_limit_mps, 60.0 / 3.6, 1e-9);

  // The taper is a lane of its own, over its whole length, with a mean width of about 1.5 m.
  const int taper_lane = *road.LaneOfLanelet(taper);
  EXPECT_NE(taper_lane, accel_lane);
  EXPECT_EQ(road.lane(taper_lane).lanelets().size(), 1u);
  EXPECT_NEAR(MeanLaneWidth(road.lane(taper_lane)), 1.5, 0.1);
  EXPECT_NEAR(road.lane(taper_lane).length(), 60.0, 0.5);
  // Lane lengths match the lanelets': the right main lane is 700 m over both lanelets.
  EXPECT_NEAR(road.lane(right_lane).length(), 700.0, 0.5);
  EXPECT_NEAR(road.lane(accel_lane).length(), 200.0, 0.5);

  // A malformed value of a known tag is an error naming its line; an unknown value of an unknown
  // tag is not.
  auto bad = tags("100 km/h", "no", "perhaps", "no");
  testing::OsmFixture bad_osm;
  bad_osm.Lanelet(bad_osm.Line(0, 50, kLaneWidth, "road_border"),
                  bad_osm.Line(0, 50, 0, "road_border"), bad);
  const std::string bad_path = bad_osm.Write("bad_offramp.osm");
  try {
    LoadRoad(bad_path, bad_osm.origin().x, bad_osm.origin().y);
    ADD_FAILURE() << "expected MapError";
  } catch (const MapError& error) {
    EXPECT_THAT(std::string(error.what()),
                AllOf(HasSubstr(bad_path + ":"), HasSubstr("lanelet relation 1: tag 'offramp'"),
                      HasSubstr("'perhaps' is not yes or no")));
  }
}

}  // namespace
}  // namespace merge
