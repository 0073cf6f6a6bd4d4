// The reactive-traffic metrics of runs.csv (metrics/run_metrics.h): traffic,
// max_imposed_decel_mps2, vehicles_braked_hard and traffic_collisions, on hand-made traces with
// known answers, and their round trip through the runs.csv columns.
#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "metrics/run_metrics.h"

namespace merge {
namespace {

constexpr double kDt = 0.04;

// n steps on a straight road along +x; lane 1 is the merge lane (start), lane 0 the target.
// The ego drives at 20 m/s and is in the target lane from step merge_step on.
SimulationTrace Trace(int n, int merge_step) {
  SimulationTrace trace;
  trace.scenario = "hand_made";
  trace.dt = kDt;
  trace.target_lane = 0;
  trace.start_lane = 1;
  trace.start_lane_length = 500.0;
  trace.ego.resize(n);
  trace.others.resize(n);
  for (int k = 0; k < n; ++k) {
    EgoSample& s = trace.ego[k];
    s.t = k * kDt;
    s.v = 20.0;
    s.x = 100.0 + 20.0 * s.t;
    s.p = s.x;
    s.lane = k >= merge_step ? 0 : 1;
    s.y = k >= merge_step ? 0.0 : -3.5;
  }
  return trace;
}

// A vehicle far behind the ego (so that no other metric cares), with the given flags.
AgentSample Vehicle(int id, int lane, double lon_accel, bool reactive, bool follows_ego) {
  AgentSample a;
  a.track_id = id;
  a.x = -500.0 - 10.0 * id;
  a.y = lane == 0 ? 0.0 : -3.5;
  a.length = 4.5;
  a.width = 1.9;
  a.lane = lane;
  a.p = a.x;
  a.reactive = reactive;
  a.lon_accel = lon_accel;
  a.follows_ego = follows_ego;
  return a;
}

TEST(TrafficMetricsTest, ReplayHasNoImposedDecelerationAndNoHardBraking) {
  SimulationTrace trace = Trace(50, 10);
  for (auto& frame : trace.others) frame.push_back(Vehicle(1, 0, -5.0, false, false));
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.traffic, "replay");
  EXPECT_TRUE(m.merged);
  EXPECT_TRUE(std::isnan(m.max_imposed_decel_mps2));
  EXPECT_EQ(m.vehicles_braked_hard, 0);
  EXPECT_EQ(m.traffic_collisions, 0);
}

TEST(TrafficMetricsTest, HardBrakingCountsDistinctVehiclesThatFollowedTheEgo) {
  SimulationTrace trace = Trace(50, 10);
  trace.traffic = "reactive";
  for (int k = 0; k < 50; ++k) {
    auto& frame = trace.others[k];
    // Track 1 follows the ego in the target lane, braking 3 m/s^2 at steps 20..29 (hard), 1 m/s^2
    // otherwise.
    frame.push_back(Vehicle(1, 0, (k >= 20 && k < 30) ? -3.0 : -1.0, true, true));
    // Track 2 brakes 2.5 m/s^2 behind the ego in the merge lane, twice (counted once).
    frame.push_back(Vehicle(2, 1, (k == 5 || k == 6) ? -2.5 : 0.0, true, k < 10));
    // Track 3 brakes 6 m/s^2 for someone else: not because of the ego.
    frame.push_back(Vehicle(3, 0, -6.0, true, false));
    // Track 4 brakes for the ego but gently (exactly at the threshold is not "harder than").
    frame.push_back(Vehicle(4, 0, -2.0, true, true));
  }
  const RunMetrics m = ComputeRunMetrics(trace);
  EXPECT_EQ(m.traffic, "reactive");
  EXPECT_EQ(m.vehicles_braked_hard, 2);  // tracks 1 and 2
  // Imposed on the new follower in the target lane: track 1's 3 m/s^2 (track 2 was behind the ego
  // in the merge lane, track 3 did not follow the ego).
  EXPECT_DOUBLE_EQ(m.max_imposed_decel_mps2, 3.0);

  MetricsSettings stricter;
  stricter.hard_brake_threshold_mps2 = 2.8;
  EXPECT_EQ(ComputeRunMetrics(trace, stricter).vehicles_braked_hard, 1);
  stricter.hard_brake_threshold_mps2 = 0.0;
  std::string error;
  EXPECT_FALSE(stricter.IsValid(&error));
}

TEST(TrafficMetricsTest, ImposedDecelerationIsZeroWithoutBrakingAndNanWithoutMerge) {
  SimulationTrace trace = Trace(50, 10);
  trace.traffic = "hybrid";
  for (auto& frame : trace.others) frame.push_back(Vehicle(1, 0, 0.4, true, true));
  EXPECT_EQ(ComputeRunMetrics(trace).max_imposed_decel_mps2, 0.0);
  SimulationTrace unmerged = Trace(50, 1000);
  for (auto& frame : unmerged.others) frame.push_back(Vehicle(1, 0, -3.0, true, true));
  const RunMetrics m = ComputeRunMetrics(unmerged);
  EXPECT_FALSE(m.merged);
  EXPECT_TRUE(std::isnan(m.max_imposed_decel_mps2));
  EXPECT_EQ(m.vehicles_braked_hard, 1);  // braking because of the ego counts merged or not
}

TEST(TrafficMetricsTest, TrafficCollisionsCountDistinctPairs) {
  SimulationTrace trace = Trace(20, 10);
  trace.traffic = "reactive";
  trace.traffic_collisions = {{0.4, 3, 5}, {0.8, 5, 3}, {1.2, 3, 7}};
  EXPECT_EQ(ComputeRunMetrics(trace).traffic_collisions, 2);
}

TEST(TrafficMetricsTest, ColumnsReadBack) {
  SimulationTrace trace = Trace(50, 10);
  trace.traffic = "reactive";
  for (auto& frame : trace.others) frame.push_back(Vehicle(1, 0, -2.5, true, true));
  trace.traffic_collisions = {{0.4, 3, 5}};
  const RunMetrics m = ComputeRunMetrics(trace);
  const auto columns = MetricsColumns(m);
  std::map<std::string, std::string> row(columns.begin(), columns.end());
  EXPECT_EQ(row.at("traffic"), "reactive");
  EXPECT_EQ(row.at("max_imposed_decel_mps2"), "2.5");
  EXPECT_EQ(row.at("vehicles_braked_hard"), "1");
  EXPECT_EQ(row.at("traffic_collisions"), "1");
  const RunMetrics back = MetricsFromColumns(row);
  EXPECT_EQ(back.traffic, "reactive");
  EXPECT_EQ(back.max_imposed_decel_mps2, 2.5);
  EXPECT_EQ(back.vehicles_braked_hard, 1);
  EXPECT_EQ(back.traffic_collisions, 1);
  EXPECT_EQ(MetricsColumns(back), columns);
  EXPECT_FALSE(IsTimingColumn("vehicles_braked_hard"));
}

}  // namespace
}  // namespace merge
