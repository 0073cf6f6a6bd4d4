// The lane projection far off the lane and on non-finite input: Lane::Project / ProjectNear and
// Road::ProjectToNearestLane / MapToLane never return NaN. Points 1 km, 10 km and 1e9 m away in
// 16 directions around the start, middle and end of straight, curved and S-shaped lanes project to
// a finite (p, d) with p in [0, length] whose centreline point is the nearest one (checked against
// a dense scan); |xy| up to 1e300 stays finite; NaN / inf input gives the documented defined
// results (models/lane.h, models/road.h).
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "models/lane.h"
#include "models/road.h"

namespace merge {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<Vec2> Arc(Vec2 centre, double r, double a0, double a1, double spacing) {
  const int n = std::max(2, static_cast<int>(std::ceil(r * std::abs(a1 - a0) / spacing)) + 1);
  std::vector<Vec2> points;
  for (int i = 0; i < n; ++i) {
    const double a = a0 + (a1 - a0) * i / (n - 1);
    points.push_back(centre + r * Vec2(std::cos(a), std::sin(a)));
  }
  return points;
}

std::vector<Vec2> Line(Vec2 from, Vec2 to, double spacing) {
  const int n = std::max(2, static_cast<int>(std::ceil((to - from).norm() / spacing)) + 1);
  std::vector<Vec2> points;
  for (int i = 0; i < n; ++i) points.push_back(from + (to - from) * (double(i) / (n - 1)));
  return points;
}

struct NamedLane {
  std::string name;
  Lane lane;
};

std::vector<NamedLane> Lanes() {
  std::vector<NamedLane> lanes;
  lanes.push_back({"straight", Lane::FromBoundaries(0, Line({0, 1.875}, {300, 1.875}, 10),
                                                    Line({0, -1.875}, {300, -1.875}, 10))});
  // A left turn of radius 300 m over 0.8 rad (counter-clockwise: left bound inside).
  lanes.push_back({"arc", Lane::FromBoundaries(0, Arc({0, 0}, 298.125, 0.0, 0.8, 10.0),
                                               Arc({0, 0}, 301.875, 0.0, 0.8, 10.0))});
  // An S-curve as two lanelets: left turn (r = 150 m), then right turn (r = 150 m).
  const double r = 150.0, w = 1.875, sweep = 0.6;
  const Vec2 c1(0.0, r);  // left turn around c1 starting at the origin heading +x
  std::vector<Vec2> left1 = Arc(c1, r - w, -kPi / 2, -kPi / 2 + sweep, 5.0);
  std::vector<Vec2> right1 = Arc(c1, r + w, -kPi / 2, -kPi / 2 + sweep, 5.0);
  const Vec2 joint = c1 + r * Vec2(std::cos(-kPi / 2 + sweep), std::sin(-kPi / 2 + sweep));
  const Vec2 c2 = joint + (joint - c1);  // mirrored centre: the right turn
  std::vector<Vec2> left2 = Arc(c2, r + w, kPi / 2 + sweep, kPi / 2, 5.0);
  std::vector<Vec2> right2 = Arc(c2, r - w, kPi / 2 + sweep, kPi / 2, 5.0);
  lanes.push_back({"s_curve", Lane(0, {left1, left2}, {right1, right2}, {1, 2})});
  return lanes;
}

// The smallest distance from xy to the centreline, scanning p every 0.05 m.
double ScanDistance(const Lane& lane, const Vec2& xy) {
  double best = kInf;
  const int n = static_cast<int>(std::ceil(lane.length() / 0.05));
  for (int i = 0; i <= n; ++i) {
    best = std::min(best, (lane.Position(lane.length() * i / n) - xy).norm());
  }
  return best;
}

void ExpectValid(const Lane& lane, const LanePoint& point) {
  EXPECT_TRUE(std::isfinite(point.p) && std::isfinite(point.d)) << point.p << ", " << point.d;
  EXPECT_GE(point.p, 0.0);
  EXPECT_LE(point.p, lane.length());
}

TEST(ProjectionGuardTest, FarPointsProjectToTheNearestCentrelinePoint) {
  for (const NamedLane& named : Lanes()) {
    const Lane& lane = named.lane;
    for (const double anchor_p : {0.0, 0.5 * lane.length(), lane.length()}) {
      const Vec2 anchor = lane.Position(anchor_p);
      for (const double distance : {1e3, 1e4, 1e9}) {
        for (int k = 0; k < 16; ++k) {
          const double angle = 2.0 * kPi * k / 16;
          const Vec2 xy = anchor + distance * Vec2(std::cos(angle), std::sin(angle));
          SCOPED_TRACE(named.name + " at p " + std::to_string(anchor_p) + ", " +
                       std::to_string(distance) + " m, direction " + std::to_string(k));
          const LanePoint point = lane.Project(xy);
          ExpectValid(lane, point);
          const double found = (lane.Position(point.p) - xy).norm();
          // Optimal to the scan's resolution (the scan's own error is below 0.05 m).
          EXPECT_LE(found, ScanDistance(lane, xy) + 1e-9 * distance + 1e-6);
          EXPECT_LE(std::abs(point.d), found * (1.0 + 1e-12) + 1e-6);
          // ProjectNear with any hint, and road-level projection, stay finite too.
          for (const double hint : {0.0, 0.5 * lane.length(), lane.length(), -5e3, 5e3}) {
            ExpectValid(lane, lane.ProjectNear(xy, hint));
          }
          ExpectValid(lane, lane.ProjectNear(xy, 0.0, kInf));
        }
      }
    }
  }
}

TEST(ProjectionGuardTest, AbsurdlyFarPointsStayFinite) {
  for (const NamedLane& named : Lanes()) {
    for (const double distance : {1e15, 1e100, 1e300}) {
      for (int k = 0; k < 8; ++k) {
        const double angle = 2.0 * kPi * k / 8 + 0.1;
        const Vec2 xy = distance * Vec2(std::cos(angle), std::sin(angle));
        SCOPED_TRACE(named.name + " " + std::to_string(distance) + " direction " +
                     std::to_string(k));
        ExpectValid(named.lane, named.lane.Project(xy));
        ExpectValid(named.lane, named.lane.ProjectNear(xy, 10.0));
      }
    }
  }
}

TEST(ProjectionGuardTest, NonFiniteInputGivesTheDocumentedResult) {
  for (const NamedLane& named : Lanes()) {
    const Lane& lane = named.lane;
    SCOPED_TRACE(named.name);
    for (const Vec2& xy :
         {Vec2(kNaN, 0.0), Vec2(0.0, kNaN), Vec2(kInf, 0.0), Vec2(-kInf, kInf), Vec2(kNaN, kNaN)}) {
      // Project: {0, 0}. ProjectNear: {hint clamped to the lane, 0}.
      const LanePoint point = lane.Project(xy);
      EXPECT_EQ(point.p, 0.0);
      EXPECT_EQ(point.d, 0.0);
      const LanePoint near = lane.ProjectNear(xy, 1e6);
      EXPECT_EQ(near.p, lane.length());
      EXPECT_EQ(near.d, 0.0);
    }
    // A non-finite hint or a NaN / negative radius: the whole lane is searched (= Project).
    const Vec2 xy = lane.Position(0.7 * lane.length()) + Vec2(3.0, -40.0);
    const LanePoint full = lane.Project(xy);
    for (const double hint : {kNaN, kInf, -kInf}) {
      const LanePoint near = lane.ProjectNear(xy, hint);
      EXPECT_EQ(near.p, full.p);
      EXPECT_EQ(near.d, full.d);
    }
    for (const double radius : {kNaN, -1.0}) {
      const LanePoint near = lane.ProjectNear(xy, 10.0, radius);
      EXPECT_EQ(near.p, full.p);
      EXPECT_EQ(near.d, full.d);
    }
    // Table lookups at a NaN p read p = 0.
    EXPECT_EQ(lane.PositionFast(kNaN), lane.PositionFast(0.0));
    EXPECT_EQ(lane.WidthFast(kNaN), lane.WidthFast(0.0));
    EXPECT_EQ(lane.CurvatureFast(kNaN), lane.CurvatureFast(0.0));
    EXPECT_TRUE(lane.ToGlobalFast(kNaN, 0.0).allFinite());
  }
}

Road TwoLaneRoad() {
  std::vector<Lane> lanes;
  lanes.push_back(Lane::FromBoundaries(0, Arc({0, 0}, 298.125, 0.0, 0.8, 10.0),
                                       Arc({0, 0}, 301.875, 0.0, 0.8, 10.0)));
  lanes.push_back(Lane::FromBoundaries(1, Arc({0, 0}, 294.375, 0.0, 0.8, 10.0),
                                       Arc({0, 0}, 298.125, 0.0, 0.8, 10.0)));
  std::vector<std::vector<NeighborInterval>> neighbors(2);
  neighbors[0].push_back({Side::kLeft, 1, 0.0, lanes[0].length(), true});
  neighbors[1].push_back({Side::kRight, 0, 0.0, lanes[1].length(), true});
  return Road(std::move(lanes), std::vector<LaneAttributes>(2), std::move(neighbors));
}

TEST(ProjectionGuardTest, RoadProjectionFarAndNonFinite) {
  const Road road = TwoLaneRoad();
  for (const double distance : {1e3, 1e4, 1e9, 1e300}) {
    for (int k = 0; k < 16; ++k) {
      const double angle = 2.0 * kPi * k / 16;
      const Vec2 xy =
          road.lane(0).Position(100.0) + distance * Vec2(std::cos(angle), std::sin(angle));
      int lane = -1;
      const LanePoint point = road.ProjectToNearestLane(xy, &lane);
      ASSERT_TRUE(lane == 0 || lane == 1) << distance << " " << k;
      ExpectValid(road.lane(lane), point);
      for (const int from : {0, 1}) {
        for (const double d : {distance, -distance}) {
          ExpectValid(road.lane(1 - from), road.MapToLane(from, 100.0, d, 1 - from));
        }
      }
    }
  }
  // Non-finite: no lane (-1) and {0, 0}; MapToLane of a non-finite p or d: {0, 0}.
  for (const Vec2& xy : {Vec2(kNaN, 0.0), Vec2(kInf, kInf), Vec2(0.0, -kInf)}) {
    int lane = 5;
    const LanePoint point = road.ProjectToNearestLane(xy, &lane);
    EXPECT_EQ(lane, -1);
    EXPECT_EQ(point.p, 0.0);
    EXPECT_EQ(point.d, 0.0);
  }
  for (const auto& [p, d] : {std::pair{kNaN, 0.0}, {10.0, kNaN}, {10.0, kInf}, {kInf, 1.0}}) {
    const LanePoint mapped = road.MapToLane(0, p, d, 1);
    EXPECT_TRUE(std::isfinite(mapped.p) && std::isfinite(mapped.d)) << p << ", " << d;
  }
  const LanePoint mapped = road.MapToLane(0, kNaN, 0.0, 1);
  EXPECT_EQ(mapped.p, 0.0);
  EXPECT_EQ(mapped.d, 0.0);
}

}  // namespace
}  // namespace merge
