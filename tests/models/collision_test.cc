// Collision (models/collision.h): the separating-axis rectangle test against FCL on random pairs,
// hand cases with known margins, and the paper's out-of-road bound test.

#include "models/collision.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <vector>

#include "models/collision_fcl.h"

namespace merge {
namespace {

constexpr double kPi = std::numbers::pi;
// Pairs whose boxes touch within this margin are ambiguous for any floating-point test.
constexpr double kTouchTolerance = 1e-9;

OrientedBox RandomBox(std::mt19937_64& rng, const Vec2& around, double spread) {
  std::uniform_real_distribution<double> offset(-spread, spread);
  std::uniform_real_distribution<double> heading(-kPi, kPi);
  std::uniform_real_distribution<double> length(0.5, 12.0);
  std::uniform_real_distribution<double> width(0.5, 3.5);
  OrientedBox box;
  box.center = around + Vec2(offset(rng), offset(rng));
  box.heading = heading(rng);
  box.length = length(rng);
  box.width = width(rng);
  return box;
}

std::string Describe(const OrientedBox& a, const OrientedBox& b) {
  std::ostringstream out;
  out.precision(17);
  out << "a{c=(" << a.center.x() << "," << a.center.y() << ") h=" << a.heading << " L=" << a.length
      << " W=" << a.width << "} b{c=(" << b.center.x() << "," << b.center.y() << ") h=" << b.heading
      << " L=" << b.length << " W=" << b.width << "} margin=" << BoxSeparation(a, b);
  return out.str();
}

TEST(CollisionTest, SatAgreesWithFclOnRandomPairs) {
  std::mt19937_64 rng(20240611);
  int overlaps = 0, separated = 0, skipped = 0, mismatches = 0;
  std::string first_mismatch;
  for (int i = 0; i < 100000; ++i) {
    const OrientedBox a = RandomBox(rng, Vec2(100.0, -50.0), 3.0);
    const OrientedBox b = RandomBox(rng, a.center, 8.0);
    const double margin = BoxSeparation(a, b);
    const bool sat = BoxesOverlap(a, b);
    // The early-out path and the margin must agree exactly; the test is symmetric.
    ASSERT_EQ(sat, margin <= 0.0) << Describe(a, b);
    ASSERT_EQ(sat, BoxesOverlap(b, a)) << Describe(a, b);
    ASSERT_NEAR(margin, BoxSeparation(b, a), 1e-12) << Describe(a, b);
    if (std::abs(margin) < kTouchTolerance) {
      ++skipped;
      continue;
    }
    const bool fcl = BoxesOverlapFcl(a, b);
    if (sat != fcl) {
      if (mismatches == 0) first_mismatch = Describe(a, b);
      ++mismatches;
    }
    (sat ? overlaps : separated)++;
  }
  EXPECT_EQ(mismatches, 0) << "first: " << first_mismatch;
  // Both outcomes well represented, near-touching pairs rare.
  EXPECT_GT(overlaps, 20000);
  EXPECT_GT(separated, 20000);
  EXPECT_LT(skipped, 10);
  RecordProperty("overlaps", overlaps);
  RecordProperty("separated", separated);
  RecordProperty("skipped", skipped);
}

// The unit-axis form (AxisBox, the POMDP model's hot loop) decides as the angle form.
TEST(CollisionTest, AxisBoxesAgreeWithOrientedBoxes) {
  std::mt19937_64 rng(77);
  int overlaps = 0, disagreements = 0;
  for (int i = 0; i < 100000; ++i) {
    const OrientedBox a = RandomBox(rng, Vec2(100.0, -50.0), 3.0);
    const OrientedBox b = RandomBox(rng, a.center, 8.0);
    if (std::abs(BoxSeparation(a, b)) < kTouchTolerance) continue;
    const AxisBox axis_a{a.center, Vec2(std::cos(a.heading), std::sin(a.heading)), a.length,
                         a.width};
    const AxisBox axis_b{b.center, Vec2(std::cos(b.heading), std::sin(b.heading)), b.length,
                         b.width};
    const bool oriented = BoxesOverlap(a, b);
    if (oriented != BoxesOverlap(axis_a, axis_b)) ++disagreements;
    overlaps += oriented ? 1 : 0;
  }
  EXPECT_EQ(disagreements, 0);
  EXPECT_GT(overlaps, 20000);
}

// Pairs placed just inside / just outside contact (margins ~1e-6 m) still agree with FCL.
TEST(CollisionTest, SatAgreesWithFclNearContact) {
  std::mt19937_64 rng(7);
  int checked = 0, mismatches = 0;
  std::string first_mismatch;
  for (int i = 0; i < 5000; ++i) {
    const OrientedBox a = RandomBox(rng, Vec2::Zero(), 0.0);
    OrientedBox b = RandomBox(rng, Vec2::Zero(), 0.0);
    std::uniform_real_distribution<double> angle(-kPi, kPi);
    const double direction = angle(rng);
    const Vec2 unit(std::cos(direction), std::sin(direction));
    // Bisect the centre distance s at which the boxes start to touch along `unit`.
    double inside = 0.0, outside = 20.0;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (inside + outside);
      b.center = mid * unit;
      (BoxSeparation(a, b) <= 0.0 ? inside : outside) = mid;
    }
    for (double scale : {1.0 - 1e-6, 1.0 + 1e-6}) {
      b.center = inside * scale * unit;
      if (std::abs(BoxSeparation(a, b)) < kTouchTolerance) continue;
      ++checked;
      if (BoxesOverlap(a, b) != BoxesOverlapFcl(a, b)) {
        if (mismatches == 0) first_mismatch = Describe(a, b);
        ++mismatches;
      }
      EXPECT_EQ(BoxesOverlap(a, b), scale < 1.0);
    }
  }
  EXPECT_EQ(mismatches, 0) << "first: " << first_mismatch;
  EXPECT_GT(checked, 9000);
}

TEST(CollisionTest, AxisAlignedMargins) {
  const OrientedBox a{Vec2(0.0, 0.0), 0.0, 4.0, 2.0};
  OrientedBox b{Vec2(5.0, 0.0), 0.0, 4.0, 2.0};
  EXPECT_NEAR(BoxSeparation(a, b), 1.0, 1e-12);
  EXPECT_FALSE(BoxesOverlap(a, b));
  EXPECT_FALSE(BoxesOverlapFcl(a, b));
  b.center = Vec2(4.0, 0.0);  // touching edges: closed rectangles overlap
  EXPECT_NEAR(BoxSeparation(a, b), 0.0, 1e-12);
  EXPECT_TRUE(BoxesOverlap(a, b));
  b.center = Vec2(3.9, 0.5);
  EXPECT_NEAR(BoxSeparation(a, b), -0.1, 1e-12);  // penetration depth 0.1 m along x
  EXPECT_TRUE(BoxesOverlap(a, b));
  EXPECT_TRUE(BoxesOverlapFcl(a, b));
  b.center = Vec2(0.0, 2.5);  // beside, 0.5 m apart laterally
  EXPECT_NEAR(BoxSeparation(a, b), 0.5, 1e-12);
  EXPECT_FALSE(BoxesOverlap(a, b));
  // Heading pi is the same rectangle.
  b.heading = kPi;
  EXPECT_NEAR(BoxSeparation(a, b), 0.5, 1e-12);
  // A 90-degree turn swaps length and width.
  b.heading = 0.5 * kPi;
  b.center = Vec2(0.0, 3.0 + 0.25);
  EXPECT_NEAR(BoxSeparation(a, b), 0.25, 1e-12);
}

TEST(CollisionTest, RotatedCornerAgainstEdge) {
  const OrientedBox a{Vec2(0.0, 0.0), 0.0, 4.0, 2.0};
  // A 2 m square turned 45 degrees: its corner points at a's front edge (x = 2).
  const double half_diagonal = std::sqrt(2.0);
  OrientedBox b{Vec2(2.0 + half_diagonal + 0.1, 0.0), 0.25 * kPi, 2.0, 2.0};
  EXPECT_NEAR(BoxSeparation(a, b), 0.1, 1e-12);
  EXPECT_FALSE(BoxesOverlap(a, b));
  EXPECT_FALSE(BoxesOverlapFcl(a, b));
  b.center.x() = 2.0 + half_diagonal - 0.1;
  EXPECT_NEAR(BoxSeparation(a, b), -0.1, 1e-12);
  EXPECT_TRUE(BoxesOverlap(a, b));
  EXPECT_TRUE(BoxesOverlapFcl(a, b));
}

TEST(CollisionTest, CornerToCornerMarginIsLowerBoundOnDistance) {
  // Two unit squares offset diagonally: distance between nearest corners is sqrt(2) * 0.5, the
  // separating-axis margin 0.5 (separation along x alone).
  const OrientedBox a{Vec2(0.0, 0.0), 0.0, 1.0, 1.0};
  const OrientedBox b{Vec2(1.5, 1.5), 0.0, 1.0, 1.0};
  EXPECT_NEAR(BoxSeparation(a, b), 0.5, 1e-12);
  EXPECT_FALSE(BoxesOverlap(a, b));
  EXPECT_FALSE(BoxesOverlapFcl(a, b));
}

TEST(CollisionTest, BoxAtUsesPoseAndSize) {
  const OrientedBox box = BoxAt(VehiclePose{Vec2(1.0, 2.0), 0.3}, 4.5, 2.0);
  EXPECT_EQ(box.center, Vec2(1.0, 2.0));
  EXPECT_EQ(box.heading, 0.3);
  EXPECT_EQ(box.length, 4.5);
  EXPECT_EQ(box.width, 2.0);
}

// ---------------------------------------------------------------- out-of-road bound test

constexpr double kLaneWidth = 3.75;
constexpr double kCarLength = 4.5;
constexpr double kCarWidth = 2.0;

// Two straight lanes along +x: lane 0 (right) centred on y = 0, lane 1 (left) on y = 3.75; lane 1
// has its right neighbour only on [0, 200] (a merge lane seen from the main lane).
Road StraightTwoLaneRoad() {
  auto line = [](double y) {
    std::vector<Vec2> points;
    for (double x = 0.0; x <= 400.0; x += 20.0) points.emplace_back(x, y);
    return points;
  };
  std::vector<Lane> lanes;
  lanes.push_back(Lane::FromBoundaries(0, line(0.5 * kLaneWidth), line(-0.5 * kLaneWidth)));
  lanes.push_back(Lane::FromBoundaries(1, line(1.5 * kLaneWidth), line(0.5 * kLaneWidth)));
  std::vector<std::vector<NeighborInterval>> neighbors(2);
  neighbors[0].push_back(NeighborInterval{Side::kLeft, 1, 0.0, 400.0, true});
  neighbors[1].push_back(NeighborInterval{Side::kRight, 0, 0.0, 200.0, true});
  return Road(std::move(lanes), std::vector<LaneAttributes>(2), std::move(neighbors));
}

TEST(RoadBoundTest, LaneBoundsWithHalfSizes) {
  // dtheta = 0: the car's side is at d -+ 1 m; the right bound is exceeded below d = -0.875.
  EXPECT_EQ(CheckLaneBounds(-0.87, 0.0, kCarLength, kCarWidth, kLaneWidth, false, true),
            RoadBound::kInside);
  EXPECT_EQ(CheckLaneBounds(-0.88, 0.0, kCarLength, kCarWidth, kLaneWidth, false, true),
            RoadBound::kRightExceeded);
  EXPECT_EQ(CheckLaneBounds(0.88, 0.0, kCarLength, kCarWidth, kLaneWidth, true, false),
            RoadBound::kLeftExceeded);
  // Unbounded sides never count.
  EXPECT_EQ(CheckLaneBounds(-3.0, 0.0, kCarLength, kCarWidth, kLaneWidth, true, false),
            RoadBound::kInside);
  EXPECT_EQ(CheckLaneBounds(3.0, 0.0, kCarLength, kCarWidth, kLaneWidth, false, true),
            RoadBound::kInside);
  // dtheta = +-0.1 rad: outermost corner at 1.0 cos(0.1) + 2.25 sin(0.1) = 1.2196294 m, on both
  // sides (the rotated rectangle's front and rear corners).
  const double extent = std::cos(0.1) + 2.25 * std::sin(0.1);
  EXPECT_NEAR(extent, 1.2196294, 1e-7);
  const double limit = 0.5 * kLaneWidth - extent;  // 0.6553706
  for (double dtheta : {0.1, -0.1}) {
    EXPECT_EQ(CheckLaneBounds(limit - 1e-6, dtheta, kCarLength, kCarWidth, kLaneWidth, true, true),
              RoadBound::kInside);
    EXPECT_EQ(CheckLaneBounds(limit + 1e-6, dtheta, kCarLength, kCarWidth, kLaneWidth, true, true),
              RoadBound::kLeftExceeded);
    EXPECT_EQ(CheckLaneBounds(-limit - 1e-6, dtheta, kCarLength, kCarWidth, kLaneWidth, true, true),
              RoadBound::kRightExceeded);
  }
  EXPECT_STREQ(ToString(RoadBound::kRightExceeded), "right_exceeded");
}

TEST(RoadBoundTest, OnlySidesWithoutNeighbourAreBounded) {
  const Road road = StraightTwoLaneRoad();
  // Lane 0: right side is the road edge, left side has lane 1.
  EXPECT_EQ(CheckRoadBounds(road, EgoState{100.0, -0.9, 20.0, 0}, 0.0, kCarLength, kCarWidth),
            RoadBound::kRightExceeded);
  EXPECT_EQ(CheckRoadBounds(road, EgoState{100.0, -0.8, 20.0, 0}, 0.0, kCarLength, kCarWidth),
            RoadBound::kInside);
  EXPECT_EQ(CheckRoadBounds(road, EgoState{100.0, 1.7, 20.0, 0}, 0.05, kCarLength, kCarWidth),
            RoadBound::kInside);
  // Lane 1: left is the edge everywhere; right has lane 0 only on [0, 200].
  EXPECT_EQ(CheckRoadBounds(road, EgoState{100.0, 0.9, 20.0, 1}, 0.0, kCarLength, kCarWidth),
            RoadBound::kLeftExceeded);
  EXPECT_EQ(CheckRoadBounds(road, EgoState{100.0, -0.9, 20.0, 1}, 0.0, kCarLength, kCarWidth),
            RoadBound::kInside);
  EXPECT_EQ(CheckRoadBounds(road, EgoState{300.0, -0.9, 20.0, 1}, 0.0, kCarLength, kCarWidth),
            RoadBound::kRightExceeded);
  // The bound agrees with the geometry: exceeded exactly when a corner of the rectangle crosses
  // the outer boundary line y = -w/2. With dtheta = -0.12 the corner offset is
  // 1.0 cos(0.12) + 2.25 sin(0.12) = 1.2622 m: d = -0.60 stays inside, d = -0.65 does not.
  const double dtheta = -0.12;
  for (double d : {-0.60, -0.65}) {
    const EgoState state{100.0, d, 20.0, 0};
    const OrientedBox box = BoxAt(EgoGlobalPose(road, state, dtheta), kCarLength, kCarWidth);
    double lowest = 1e9;
    for (double sl : {-0.5, 0.5}) {
      for (double sw : {-0.5, 0.5}) {
        const Vec2 corner = box.center +
                            sl * box.length * Vec2(std::cos(box.heading), std::sin(box.heading)) +
                            sw * box.width * Vec2(-std::sin(box.heading), std::cos(box.heading));
        lowest = std::min(lowest, corner.y());
      }
    }
    const bool corner_outside = lowest < -0.5 * kLaneWidth;
    EXPECT_EQ(corner_outside, d < -0.62) << "d=" << d;
    EXPECT_EQ(
        CheckRoadBounds(road, state, dtheta, kCarLength, kCarWidth) == RoadBound::kRightExceeded,
        corner_outside)
        << "d=" << d;
  }
}

}  // namespace
}  // namespace merge
