#include "scenarios/mining/merge_miner.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "scenarios/scenario.h"
#include "tests/recordings/osm_fixture.h"

namespace merge::mining {
namespace {

namespace fs = std::filesystem;
using merge::testing::OsmFixture;

const fs::path kSource = MERGE_SOURCE_DIR;
const fs::path kDataset = kSource / "data/exid_synthetic";

// ---- The shipped recordings: exactly the three hand-picked merges ------------------------------

TEST(MergeMinerShipped, FindsExactlyThePaperScenarios) {
  DatasetMiner miner(kDataset, MinerParams());
  const std::vector<int> ids = DatasetRecordingIds(kDataset);
  ASSERT_EQ(ids, (std::vector<int>{93, 94, 95}));
  const LoadedRoad road = [] {
    const DatasetRecording located = LocateRecording(kDataset, 93);
    return LoadRoad(located.map.string(), located.meta.x_utm_origin, located.meta.y_utm_origin);
  }();
  for (int index = 1; index <= 3; ++index) {
    const fs::path yaml = kSource / "configs/scenarios" / fmt::format("scenario{}.yaml", index);
    const ScenarioSpec scenario = LoadScenario(yaml);
    const RecordingMergeResult result = miner.Mine(scenario.recording_id);
    ASSERT_EQ(result.merges.size(), 1u) << yaml;
    EXPECT_EQ(result.ramp_tracks, 1);
    EXPECT_TRUE(result.skipped.empty());
    const MergeRecord& merge = result.merges[0];
    // The hand-picked choices of the first version of these files (ego track, target lane,
    // start at the acceleration lane's beginning; scenario 2 as regenerated in issue 20) ...
    const std::map<int, std::pair<int, int>> hand_picked = {{1, {7, 426}}, {2, {14, 427}},
                                                            {3, {11, 427}}};
    EXPECT_EQ(merge.ego_track_id, hand_picked.at(index).first);
    EXPECT_EQ(merge.start_frame, hand_picked.at(index).second);
    EXPECT_EQ(road.road.LaneOfLanelet(merge.target_lanelet_id), road.road.LaneOfLanelet(1015));
    // ... and the committed files are the miner's output, field by field.
    EXPECT_EQ(merge.ego_track_id, scenario.ego_track_id) << yaml;
    EXPECT_EQ(merge.start_frame, scenario.start_frame) << yaml;
    EXPECT_EQ(merge.duration_s, scenario.duration_s) << yaml;
    EXPECT_EQ(merge.target_lanelet_id, scenario.target_lanelet_id) << yaml;
    // The paper's timing: scenario 1 changes lane within ~4 s, 2 and 3 after ~8 s.
    if (index == 1) {
      EXPECT_LT(merge.human_merge_time_s, 4.0);
    } else {
      EXPECT_NEAR(merge.human_merge_time_s, 7.6, 0.5);
    }
    EXPECT_NEAR(merge.accel_lane_parallel_m, 250.0, 10.0);  // LocationParams: 350..600
  }
}

TEST(MergeMinerShipped, ColumnSelectionReadsTheSameValues) {
  const RecordingFiles files = RecordingFilesIn(kDataset / "data", 94);
  const Recording full = ReadRecording(files);
  ReadOptions options;
  options.columns = MinerColumns();
  const Recording partial = ReadRecording(files, options);
  ASSERT_EQ(partial.num_rows(), full.num_rows());
  EXPECT_FALSE(partial.rows().Complete());
  EXPECT_TRUE(full.rows().Complete());
  EXPECT_EQ(partial.rows().x_center, full.rows().x_center);
  EXPECT_EQ(partial.rows().lanelet_id.values, full.rows().lanelet_id.values);
  EXPECT_EQ(partial.rows().lane_change, full.rows().lane_change);
  EXPECT_TRUE(partial.rows().heading.empty());
  EXPECT_TRUE(partial.rows().lead_dhw.empty());
  // Row() of an absent column gives TrackRow's default.
  EXPECT_EQ(partial.rows().Row(10).heading, 0.0);
  EXPECT_EQ(partial.rows().Row(10).lead_id, -1);
  EXPECT_EQ(partial.rows().Row(10).x_center, full.rows().Row(10).x_center);
  EXPECT_THROW(WriteRecording(partial, fs::path(::testing::TempDir()) / "partial", 94),
               std::invalid_argument);
}

// ---- A recording with several ramp vehicles -----------------------------------------------------
//
// A straight location (x along the road, local frame): two main lanes y in [0, 3.75] (right) and
// [3.75, 7.5]; a ramp R0 (x 100..200, y in [-14, -10.25]) that splits into the entry R1 (rising to
// the acceleration lane at x = 300, onramp=yes) and an exit X (offramp=yes); the acceleration
// lane A (x 300..500) and its taper T (500..560), both onramp=yes, beside the right main lane
// with a dashed line. Vehicles drive scripted paths at constant speeds; the recording's lanelet
// columns come from the road (the lanelet under the centre) as in ExiD.

constexpr double kW = 3.75;
constexpr double kFps = 25.0;
constexpr double kRecordingSeconds = 130.0;

struct Location {
  std::string osm;
  std::int64_t right_main_beside_accel = 0;  // the right main lane's lanelet over x 300..500
  std::int64_t exit_lanelet = 0;
};

Location MakeLocation(OsmFixture* osm) {
  Location out;
  const std::vector<double> cuts = {0, 300, 500, 560, 900};
  std::vector<std::int64_t> right_main;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double x0 = cuts[k], x1 = cuts[k + 1];
    const std::int64_t top = osm->Line(x0, x1, 2 * kW, "road_border");
    const std::int64_t middle = osm->Line(x0, x1, kW, "line_thin", "dashed");
    const bool beside_ramp = x0 >= 300 && x1 <= 560;
    const std::int64_t bottom = beside_ramp ? osm->Line(x0, x1, 0, "line_thin", "dashed")
                                            : osm->Line(x0, x1, 0, "road_border");
    osm->Lanelet(top, middle);
    right_main.push_back(osm->Lanelet(middle, bottom));
    if (x0 == 300) {
      auto tags = OsmFixture::HighwayTags();
      tags["onramp"] = "yes";
      tags["speed_limit"] = "none";
      osm->Lanelet(bottom, osm->Line(300, 500, -kW, "road_border"), tags);
    }
    if (x0 == 500) {
      auto tags = OsmFixture::HighwayTags();
      tags["onramp"] = "yes";
      osm->Lanelet(bottom, osm->Way({{500, -kW}, {530, -kW / 2}, {560, 0}}, "road_border"), tags);
    }
  }
  out.right_main_beside_accel = right_main[1];
  // The ramp and its split into the entry and an exit.
  const std::int64_t r0_left = osm->Line(100, 200, -10.25, "road_border");
  const std::int64_t r0_right = osm->Line(100, 200, -14, "road_border");
  osm->Lanelet(r0_left, r0_right);  // untagged: a ramp by leading into one
  auto rising = [](double y0, double y1) {
    std::vector<Vec2> points;
    for (int k = 0; k <= 10; ++k) points.emplace_back(200 + 10 * k, y0 + (y1 - y0) * k / 10.0);
    return points;
  };
  auto onramp = OsmFixture::HighwayTags();
  onramp["onramp"] = "yes";
  onramp["interchange"] = "no";
  osm->Lanelet(osm->Way(rising(-10.25, 0), "road_border"),
               osm->Way(rising(-14, -kW), "road_border"), onramp);
  auto offramp = OsmFixture::HighwayTags();
  offramp["offramp"] = "yes";
  out.exit_lanelet = osm->Lanelet(osm->Way(rising(-10.25, -20.25), "road_border"),
                                  osm->Way(rising(-14, -24), "road_border"), offramp);
  out.osm = osm->Text();
  return out;
}

struct Vehicle {
  int id = 0;
  double length = 4.5;
  double width = 1.9;
  std::string cls = "car";
  // Centre at time t, or nullopt when the vehicle is not in the recording.
  std::function<std::optional<Vec2>(double)> at;
};

double MinimumJerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10 + u * (-15 + 6 * u));
}

// A ramp vehicle: on R0 at x = 100 at time t0, speed v; into the entry (or the exit) at x = 200;
// a 4 s lane change into the right main lane starting at x = lc_x (entry only); gone after
// x = 895 or, on the exit, x = 300, or at t_end.
Vehicle RampVehicle(int id, double t0, double v, double lc_x, bool exit, double t_end = 1e9) {
  Vehicle vehicle;
  vehicle.id = id;
  vehicle.at = [=](double t) -> std::optional<Vec2> {
    if (t < t0 || t > t_end) return std::nullopt;
    const double x = 100 + v * (t - t0);
    double y = -12.125;
    if (x >= 200)
      y = exit ? -12.125 - 10.0 * std::min(1.0, (x - 200) / 100)
               : -12.125 + 10.25 * std::min(1.0, (x - 200) / 100);
    if (exit && x > 300) return std::nullopt;
    if (!exit && x >= lc_x) y = -kW / 2 + kW * MinimumJerk((x - lc_x) / (4.0 * v));
    if (x > 895) return std::nullopt;
    return Vec2(x, y);
  };
  return vehicle;
}

// A right-main-lane vehicle at position x_ref at time t_ref, constant speed v.
Vehicle MainVehicle(int id, double x_ref, double t_ref, double v, bool truck = false) {
  Vehicle vehicle;
  vehicle.id = id;
  if (truck) {
    vehicle.length = 12.0;
    vehicle.width = 2.5;
    vehicle.cls = "truck";
  }
  vehicle.at = [=](double t) -> std::optional<Vec2> {
    const double x = x_ref + v * (t - t_ref);
    if (x < 0 || x > 895) return std::nullopt;
    return Vec2(x, kW / 2);
  };
  return vehicle;
}

Recording MakeRecording(const std::vector<Vehicle>& vehicles, const Road& road,
                        const LaneletGraph& graph) {
  RecordingMeta meta;
  meta.recording_id = 1;
  meta.location_id = 1;
  meta.frame_rate = kFps;
  meta.duration = kRecordingSeconds;
  std::vector<TrackMeta> tracks;
  TrackColumns rows;
  const int frames = static_cast<int>(kRecordingSeconds * kFps);
  for (const Vehicle& vehicle : vehicles) {
    TrackMeta meta_row{vehicle.id, -1, -1, 0, vehicle.width, vehicle.length, vehicle.cls};
    std::int64_t previous_lanelet = -1;
    for (int f = 0; f <= frames; ++f) {
      const double t = f / kFps;
      const std::optional<Vec2> xy = vehicle.at(t);
      if (!xy) {
        if (meta_row.num_frames > 0) break;  // one contiguous life
        continue;
      }
      const std::optional<Vec2> ahead = vehicle.at(t + 1.0 / kFps);
      const std::optional<Vec2> behind = vehicle.at(t - 1.0 / kFps);
      const Vec2 velocity = ahead ? Vec2((*ahead - *xy) * kFps)
                                  : (behind ? Vec2((*xy - *behind) * kFps) : Vec2(0, 0));
      int lane = -1;
      const LanePoint point = road.ProjectToNearestLane(*xy, &lane);
      const std::int64_t lanelet = road.lane(lane).LaneletAt(point.p);
      int lane_change = 0;
      if (previous_lanelet >= 0 && lanelet != previous_lanelet) {
        const auto& next = graph.successors.at(previous_lanelet);
        if (std::find(next.begin(), next.end(), lanelet) == next.end()) lane_change = 1;
      }
      previous_lanelet = lanelet;
      if (meta_row.num_frames == 0) meta_row.initial_frame = f;
      meta_row.final_frame = f;
      TrackRow row;
      row.track_id = vehicle.id;
      row.frame = f;
      row.track_lifetime = meta_row.num_frames++;
      row.x_center = xy->x();
      row.y_center = xy->y();
      row.heading = std::atan2(velocity.y(), velocity.x());
      row.width = vehicle.width;
      row.length = vehicle.length;
      row.x_velocity = velocity.x();
      row.y_velocity = velocity.y();
      row.lon_velocity = velocity.norm();
      const double offset = point.d;
      const double width = road.lane(lane).Width(point.p);
      row.lat_lane_center_offset = std::span<const double>(&offset, 1);
      row.lane_width = std::span<const double>(&width, 1);
      row.lanelet_id = std::span<const std::int64_t>(&lanelet, 1);
      row.lon_lanelet_pos = std::span<const double>(&offset, 1);
      row.lanelet_length = std::span<const double>(&width, 1);
      row.lane_change = lane_change;
      rows.AppendRow(row);
    }
    tracks.push_back(meta_row);
  }
  meta.num_tracks = meta.num_vehicles = static_cast<int>(tracks.size());
  return Recording(meta, std::move(tracks), std::move(rows), false);
}

TEST(MergeMinerMixed, MergerExitCutOffAndCongestedMerger) {
  OsmFixture osm;
  const Location location = MakeLocation(&osm);
  const Lanelet2Map map = ParseLanelet2Map(location.osm, "mixed.osm", osm.origin());
  const LaneletGraph graph = BuildLaneletGraph(map);
  Road road = BuildRoad(map);

  std::vector<Vehicle> vehicles;
  // 1: free-flow merger, crossing at x = 400, t = 15 s, between a truck 80 m ahead (centres)
  //    and a car 50 m behind, both at 22 m/s.
  vehicles.push_back(RampVehicle(1, 0.0, 20.0, 360.0, false));
  vehicles.push_back(MainVehicle(2, 480.0, 15.0, 22.0, /*truck=*/true));
  vehicles.push_back(MainVehicle(3, 350.0, 15.0, 22.0));
  // 4: takes the exit.
  vehicles.push_back(RampVehicle(4, 2.0, 18.0, 0.0, true));
  // 5: still on the ramp when the recording ends.
  vehicles.push_back(RampVehicle(5, 120.0, 20.0, 1e9, false));
  // 6: merges in congestion at 6 m/s, crossing at x = 480, t = 100 s, into a platoon spaced 11 m
  //    (centres) with a gap of 6.9 m in front and 11.1 m behind it (bumper to bumper).
  const double t_cross = 100.0, x_cross = 480.0, v_jam = 6.0;
  vehicles.push_back(RampVehicle(6, t_cross - (x_cross - 100.0) / v_jam, v_jam, x_cross - 12.0,
                                 false));
  int id = 10;
  for (int j = 0; j <= 8; ++j)
    vehicles.push_back(MainVehicle(id++, x_cross + 11.4 + 11 * j, t_cross, v_jam));
  for (int j = 0; j <= 40; ++j)
    vehicles.push_back(MainVehicle(id++, x_cross - 15.6 - 11 * j, t_cross, v_jam));
  const Recording recording = MakeRecording(vehicles, road, graph);
  const MinerMap miner_map(LoadedRoad{map, std::move(road)});

  const RecordingMergeResult result = MineRecording(recording, miner_map);
  EXPECT_EQ(result.ramp_tracks, 4);
  ASSERT_EQ(result.merges.size(), 2u);
  ASSERT_EQ(result.skipped_tracks.size(), 2u);
  EXPECT_EQ(result.skipped_tracks[0], std::make_pair(4, SkipReason::kTakesExit));
  EXPECT_EQ(result.skipped_tracks[1], std::make_pair(5, SkipReason::kCutOffByRecording));

  const MergeRecord& free = result.merges[0];
  EXPECT_EQ(free.ego_track_id, 1);
  EXPECT_EQ(free.target_lanelet_id, location.right_main_beside_accel);
  EXPECT_NEAR(free.lane_change_frame, 15.0 * kFps, 2);
  // Start: the first frame on the acceleration lane (x = 300 at 10 s), 5 s before the change.
  EXPECT_NEAR(free.start_frame, 10.0 * kFps, 1);
  EXPECT_NEAR(free.human_merge_time_s, 5.0, 0.1);
  EXPECT_NEAR(free.ego_speed_mps, 20.0, 0.1);
  EXPECT_EQ(free.leader_track_id, 2);
  EXPECT_EQ(free.follower_track_id, 3);
  EXPECT_NEAR(*free.front_gap_m, 80.0 - (12.0 + 4.5) / 2, 0.5);
  EXPECT_NEAR(*free.rear_gap_m, 50.0 - 4.5, 0.5);
  EXPECT_NEAR(*free.rear_gap_s, *free.rear_gap_m / 22.0, 0.05);
  EXPECT_TRUE(free.truck_bounds_gap);
  EXPECT_EQ(free.target_lane_vehicles, 2);
  EXPECT_NEAR(free.accel_lane_parallel_m, 206.0, 6.0);  // 200 m + the taper's first metres
  EXPECT_NEAR(free.lane_left_at_merge_m, 160.0, 1.0);
  // The end: past the taper's end (x = 560 at 23 s) + 4 s margin, rounded up to 5 s steps.
  EXPECT_EQ(std::fmod(free.duration_s, 5.0), 0.0);
  EXPECT_GE(free.duration_s, (27.0 - 10.0));

  const MergeRecord& jam = result.merges[1];
  EXPECT_EQ(jam.ego_track_id, 6);
  EXPECT_NEAR(jam.lane_change_frame, t_cross * kFps, 2);
  EXPECT_NEAR(jam.human_merge_time_s, 8.0, 0.05);  // the lead: on the acceleration lane long before
  EXPECT_NEAR(*jam.front_gap_m, 6.9, 0.3);
  EXPECT_NEAR(*jam.rear_gap_m, 11.1, 0.3);
  EXPECT_NEAR(*jam.front_gap_s, 6.9 / v_jam, 0.1);
  EXPECT_FALSE(jam.truck_bounds_gap);
  EXPECT_GT(jam.density_veh_per_km, 70.0);  // one vehicle per 11 m: ~90 veh/km
  EXPECT_NEAR(*jam.target_lane_mean_speed_mps, v_jam, 0.1);
  EXPECT_GT(jam.target_lane_vehicles, 20);
  EXPECT_LT(jam.accel_left_at_merge_m, 30.0);
  EXPECT_NEAR(jam.lane_left_at_merge_m, 80.0, 1.0);
  // Cut at the recording's end, not beyond.
  EXPECT_LE(jam.start_frame + jam.duration_s * kFps, kRecordingSeconds * kFps + 0.5);

  // A longer lead than the time on the ramp is clipped to the track's start; a start closer than
  // min_lead_s to the change is skipped.
  MinerParams strict;
  strict.min_lead_s = 20.0;
  const RecordingMergeResult early = MineRecording(recording, miner_map, strict);
  EXPECT_EQ(early.skipped.at(SkipReason::kStartsMidLaneChange), 1);  // track 1: 15 s of life
  ASSERT_EQ(early.merges.size(), 1u);
  EXPECT_EQ(early.merges[0].ego_track_id, 6);
  EXPECT_NEAR(early.merges[0].human_merge_time_s, 20.0, 0.05);
}

TEST(MergeMinerIndex, RowHasEveryColumn) {
  MergeRecord m;
  m.recording_id = 7;
  m.ego_track_id = 12;
  m.front_gap_m = 5.0;
  const std::string row = IndexRow(m, "r07_t12.yaml");
  EXPECT_EQ(std::count(row.begin(), row.end(), ',') + 1,
            static_cast<long>(IndexColumns().size()));
  EXPECT_EQ(row.substr(0, 20), "r07_t12,r07_t12.yaml");
  EXPECT_EQ(m.ScenarioName(), "r07_t12");
}

}  // namespace
}  // namespace merge::mining
