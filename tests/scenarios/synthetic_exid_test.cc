// Tests of the synthetic ExiD generator (scenarios/synthetic/) and round trips of the
// committed dataset data/exid_synthetic through the map, recording and scenario readers.
#include "scenarios/synthetic/paper_scenarios.h"
#include "scenarios/synthetic/paper_traffic.h"
#include "utilities/sampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "models/collision.h"
#include "recordings/exid/exid_recording.h"
#include "recordings/lanelet2/lanelet2_map.h"
#include "recordings/lanelet2/road_builder.h"
#include "scenarios/scenario.h"
#include "simulation/simulator.h"

namespace merge::synthetic {

using sampling::Uniform01;
using sampling::Normal;
using sampling::ClampedNormal;
using sampling::MinimumJerkBlend;
namespace {

namespace fs = std::filesystem;

const fs::path kDatasetRoot = fs::path(MERGE_SOURCE_DIR) / "data" / "exid_synthetic";
const fs::path kScenarioDir = fs::path(MERGE_SOURCE_DIR) / "configs" / "scenarios";

const SyntheticLocation& Location() {
  static const SyntheticLocation location;
  return location;
}

const SyntheticScenario& Scenario(int index) {
  static const std::vector<SyntheticScenario> scenarios = PaperScenarios();
  return scenarios.at(index);
}

// Each paper scenario generated once for the tests below that only read it.
const GeneratedRecording& Generated(int index) {
  static std::map<int, GeneratedRecording> generated;
  auto it = generated.find(index);
  if (it == generated.end()) {
    it = generated.emplace(index, GenerateRecording(Location(), Scenario(index))).first;
  }
  return it->second;
}
const GeneratedRecording& Scenario1() { return Generated(0); }

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(SyntheticSampling, MinimumJerkBlendHasZeroSlopeAtBothEnds) {
  EXPECT_DOUBLE_EQ(MinimumJerkBlend(0.0), 0.0);
  EXPECT_DOUBLE_EQ(MinimumJerkBlend(1.0), 1.0);
  EXPECT_DOUBLE_EQ(MinimumJerkBlend(0.5), 0.5);
  EXPECT_DOUBLE_EQ(MinimumJerkBlend(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(MinimumJerkBlend(2.0), 1.0);
  const double h = 1e-4;
  EXPECT_NEAR((MinimumJerkBlend(h) - MinimumJerkBlend(0.0)) / h, 0.0, 1e-6);
  EXPECT_NEAR((MinimumJerkBlend(1.0) - MinimumJerkBlend(1.0 - h)) / h, 0.0, 1e-6);
}

TEST(SyntheticSampling, SamplersAreDeterministicAndInRange) {
  std::mt19937_64 a(7), b(7);
  double sum = 0.0, sum_sq = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double u = Uniform01(a);
    ASSERT_EQ(u, Uniform01(b));
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const double x = Normal(a, 2.0, 3.0);
    ASSERT_EQ(x, Normal(b, 2.0, 3.0));
    sum += x;
    sum_sq += x * x;
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 2.0, 0.1);
  EXPECT_NEAR(std::sqrt(sum_sq / n - mean * mean), 3.0, 0.1);
  for (int i = 0; i < 100; ++i) {
    const double c = ClampedNormal(a, 0.0, 100.0, -1.0, 1.0);
    EXPECT_GE(c, -1.0);
    EXPECT_LE(c, 1.0);
  }
}

TEST(SyntheticLocationTest, MapMatchesTheSpecifiedGeometry) {
  const SyntheticLocation& loc = Location();
  const LocationParams& p = loc.params();
  // Lanelets 20-150 m long, boundary nodes 5-30 m apart.
  for (const SynthLanelet& l : loc.lanelets()) {
    for (bool left : {true, false}) {
      const std::vector<Vec2> points = loc.BoundPoints(l, left);
      double length = 0.0;
      for (std::size_t k = 1; k < points.size(); ++k) {
        const double step = (points[k] - points[k - 1]).norm();
        EXPECT_GE(step, 5.0) << "lanelet " << l.id;
        EXPECT_LE(step, 30.0) << "lanelet " << l.id;
        length += step;
      }
      if (!(l.corridor == Corridor::kMerge && !left && l.to_s > p.taper_start)) {
        EXPECT_GE(length, 20.0) << "lanelet " << l.id;
      }
      EXPECT_LE(length, 150.0) << "lanelet " << l.id;
    }
  }
  // The mainline curve has radius >= 1000 m and covers the merge zone.
  double max_curvature = 0.0;
  for (double s = 0.0; s <= p.road_length; s += 1.0) {
    max_curvature = std::max(max_curvature, std::abs(loc.ReferenceCurvature(s)));
  }
  EXPECT_LE(max_curvature, 1.0 / 1000.0);
  EXPECT_GT(loc.ReferenceCurvature(p.accel_start), 0.0);
  EXPECT_GT(loc.ReferenceCurvature(p.taper_end), 0.0);
  // Widths: 3.75 m lanes, a 2.5-3 m shoulder, 250 m parallel acceleration lane, 60 m taper to 0.
  EXPECT_DOUBLE_EQ(loc.Width(Corridor::kRightMain, 500.0), 3.75);
  EXPECT_GE(p.shoulder_width, 2.5);
  EXPECT_LE(p.shoulder_width, 3.0);
  EXPECT_NEAR(p.taper_start - p.accel_start, 250.0, 1e-9);
  EXPECT_NEAR(p.taper_end - p.taper_start, 60.0, 1e-9);
  EXPECT_DOUBLE_EQ(loc.Width(Corridor::kMerge, p.taper_end), 0.0);
  // Node, way and relation ids each count up from 1000 (overlapping id spaces).
  EXPECT_EQ(loc.nodes().front().id, 1000);
  EXPECT_EQ(loc.ways().front().id, 1000);
  EXPECT_EQ(loc.lanelets().front().id, 1000);
}

TEST(SyntheticLocationTest, OsmTextReadsBackAsTheIntendedRoad) {
  const SyntheticLocation& loc = Location();
  const LocationParams& p = loc.params();
  const Lanelet2Map map = ParseLanelet2Map(Lanelet2OsmText(loc), "synthetic", p.utm_origin);
  ASSERT_EQ(map.lanelets.size(), loc.lanelets().size());
  // Nodes round-trip through lat/lon to well below a millimetre.
  for (const SynthNode& n : loc.nodes()) {
    ASSERT_LT((map.node(n.id).xy - n.xy).norm(), 1e-3) << "node " << n.id;
  }
  const Road road = BuildRoad(map);
  ASSERT_EQ(road.num_lanes(), 5);  // two main lanes, the ramp, two shoulders
  int ending_onramps = 0, shoulders = 0;
  for (int i = 0; i < road.num_lanes(); ++i) {
    const LaneAttributes& attributes = road.attributes(i);
    if (attributes.is_onramp) {
      ++ending_onramps;
      EXPECT_TRUE(attributes.ends);
      EXPECT_NEAR(road.lane(i).Width(road.lane(i).length()), 0.0, 1e-6);
      // Dashed boundary to the right main lane over the acceleration lane and the taper.
      const double p_mid = road.lane(i).Project(loc.ToGlobal(475.0, -1.875)).p;
      EXPECT_TRUE(road.ChangeTargetAt(i, Side::kLeft, p_mid).has_value());
    }
    if (attributes.is_shoulder) ++shoulders;
    EXPECT_NEAR(attributes.speed_limit_mps, 120.0 / 3.6, 1e-9);
  }
  EXPECT_EQ(ending_onramps, 1);
  EXPECT_EQ(shoulders, 2);
}

TEST(SyntheticGeneration, IsDeterministic) {
  const GeneratedRecording& first = Scenario1();
  const GeneratedRecording second = GenerateRecording(Location(), Scenario(0));
  const TrackColumns& a = first.recording.rows();
  const TrackColumns& b = second.recording.rows();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.track_id, b.track_id);
  EXPECT_EQ(a.frame, b.frame);
  EXPECT_EQ(a.x_center, b.x_center);
  EXPECT_EQ(a.y_center, b.y_center);
  EXPECT_EQ(a.heading, b.heading);
  EXPECT_EQ(a.x_velocity, b.x_velocity);
  EXPECT_EQ(a.lon_acceleration, b.lon_acceleration);
  EXPECT_EQ(a.lanelet_id.values, b.lanelet_id.values);
  EXPECT_EQ(a.lead_id, b.lead_id);
  EXPECT_EQ(first.ego_track_id, second.ego_track_id);
  EXPECT_EQ(first.start_frame, second.start_frame);
  // A different base seed gives different traffic.
  GeneratorParams other;
  other.seed = 99;
  const GeneratedRecording third = GenerateRecording(Location(), Scenario(0), other);
  EXPECT_NE(third.recording.rows().x_center, a.x_center);
}

TEST(SyntheticGeneration, NoTwoWrittenBoxesOverlap) {
  const Recording& rec = Scenario1().recording;
  const TrackColumns& rows = rec.rows();
  for (int frame = rec.first_frame(); frame <= rec.last_frame(); ++frame) {
    const auto present = rec.RowsAtFrame(frame);
    for (std::size_t i = 0; i < present.size(); ++i) {
      const std::size_t r = present[i];
      const OrientedBox a{Vec2(rows.x_center[r], rows.y_center[r]), rows.heading[r],
                          rows.length[r], rows.width[r]};
      for (std::size_t j = i + 1; j < present.size(); ++j) {
        const std::size_t q = present[j];
        const OrientedBox b{Vec2(rows.x_center[q], rows.y_center[q]), rows.heading[q],
                            rows.length[q], rows.width[q]};
        ASSERT_FALSE(BoxesOverlap(a, b)) << "tracks " << rows.track_id[r] << " and "
                                         << rows.track_id[q] << " at frame " << frame;
      }
    }
  }
  EXPECT_GT(Scenario1().summary.min_box_separation, 0.0);
}

TEST(SyntheticGeneration, LaneChangesHaveFourToSixSecondLateralProfiles) {
  const GeneratedRecording& generated = Scenario1();
  ASSERT_FALSE(generated.lane_changes.empty());
  bool merger_seen = false;
  for (const LaneChangeRecord& lc : generated.lane_changes) {
    EXPECT_GE(lc.duration, 4.0);
    EXPECT_LE(lc.duration, 6.0);
    if (!lc.merger) continue;
    merger_seen = true;
    // In the written data: the merger's lateral position relative to the right main lane moves
    // by one lane width, with the quintic's 10 %-90 % rise time 0.554 T.
    ASSERT_EQ(lc.track_id, generated.ego_track_id);
    const Recording& rec = generated.recording;
    const Lane& target = Location().lane(Corridor::kRightMain);
    const double fps = rec.meta().frame_rate;
    const int f0 = static_cast<int>(std::lround(lc.start_time * fps));
    const int f1 = static_cast<int>(std::lround((lc.start_time + lc.duration) * fps));
    auto lateral = [&](int frame) {
      const auto row = rec.StateAt(lc.track_id, frame);
      EXPECT_TRUE(row.has_value());
      return target.Project(Vec2(row->x_center, row->y_center)).d;
    };
    const double d0 = lateral(f0), d1 = lateral(f1);
    EXPECT_NEAR(d1 - d0, 3.75, 0.4);
    int f10 = -1, f90 = -1;
    for (int f = f0; f <= f1; ++f) {
      const double progress = (lateral(f) - d0) / (d1 - d0);
      if (f10 < 0 && progress >= 0.1) f10 = f;
      if (f90 < 0 && progress >= 0.9) f90 = f;
    }
    ASSERT_GE(f10, 0);
    ASSERT_GE(f90, 0);
    const double duration_estimate = (f90 - f10) / fps / 0.554;
    EXPECT_GE(duration_estimate, 3.7);
    EXPECT_LE(duration_estimate, 6.3);
    // Steady before and after.
    EXPECT_LT(std::abs(lateral(f0) - lateral(f0 - 25)), 0.3);
    EXPECT_LT(std::abs(lateral(f1 + 25) - lateral(f1)), 0.3);
  }
  EXPECT_TRUE(merger_seen);
}

TEST(SyntheticGeneration, VelocitiesAndAccelerationsMatchPositionDifferences) {
  const Recording& rec = Scenario1().recording;
  const TrackColumns& rows = rec.rows();
  const double dt = 1.0 / rec.meta().frame_rate;
  double worst_v = 0.0, worst_a = 0.0, worst_lon = 0.0;
  for (std::size_t t = 0; t < rec.tracks().size(); ++t) {
    const RowRange range = rec.TrackRows(static_cast<int>(t));
    for (std::size_t r = range.begin + 1; r + 1 < range.end; ++r) {
      const double vx = (rows.x_center[r + 1] - rows.x_center[r - 1]) / (2 * dt);
      const double vy = (rows.y_center[r + 1] - rows.y_center[r - 1]) / (2 * dt);
      worst_v = std::max({worst_v, std::abs(vx - rows.x_velocity[r]),
                          std::abs(vy - rows.y_velocity[r])});
      const double ax = (rows.x_velocity[r + 1] - rows.x_velocity[r - 1]) / (2 * dt);
      worst_a = std::max(worst_a, std::abs(ax - rows.x_acceleration[r]));
      // The speed is almost all longitudinal.
      worst_lon = std::max(worst_lon, std::abs(std::hypot(rows.x_velocity[r], rows.y_velocity[r]) -
                                               rows.lon_velocity[r]));
    }
  }
  EXPECT_LT(worst_v, 5e-3);   // positions and velocities are written to 1e-4
  EXPECT_LT(worst_a, 5e-3);
  EXPECT_LT(worst_lon, 0.05);
}

// ---- Round trips of the committed dataset ------------------------------------------------------

const Truth& TruthAt(const Agent& agent, int frame) {
  return agent.log.at(frame - agent.log.front().frame);
}

TEST(SyntheticGeneration, TheHumanTakesTheFirstGapItsRuleAccepts) {
  // From its arrival on the acceleration lane to its lane change, the gap alongside (found here
  // from the logged true states, not from the simulation's own neighbour search) fails the
  // human's rule at every frame, and the gap it takes passes it.
  for (int index = 0; index < 3; ++index) {
    const GeneratedRecording& g = Generated(index);
    const Design design = DesignFor(Scenario(index).kind);
    const Agent& merger = g.agents.at(g.merger_uid);
    const int lc_frame =
        g.start_frame + static_cast<int>(std::llround(g.summary.lane_change_start_time * 25.0));
    ASSERT_GE(lc_frame, g.start_frame) << Scenario(index).name;
    for (int f = g.start_frame; f <= lc_frame; ++f) {
      std::vector<LoggedGap> gaps =
          TargetLaneGaps(Location(), g.agents, g.merger_uid, f, Corridor::kRightMain);
      const auto alongside = std::find_if(gaps.begin(), gaps.end(),
                                          [](const LoggedGap& gap) { return gap.alongside; });
      ASSERT_NE(alongside, gaps.end());
      const bool accepted =
          PaperMergerAccepts(alongside->view, TruthAt(merger, f).v, design.lc_duration);
      EXPECT_EQ(accepted, f == lc_frame)
          << Scenario(index).name << " frame " << f << " (" << (f - g.start_frame) / 25.0
          << " s after arrival): lead gap " << alongside->view.lead_gap << " m, lag gap "
          << alongside->view.lag_gap << " m";
    }
  }
}

TEST(SyntheticGeneration, DenseMergeHasNoGapWithinReachForFiveSeconds) {
  // Scenario 2 (the paper's dense merge): at ~22 m/s no gap within 40 m of the merger fits it
  // for 5 s after its arrival, neither by its rule nor with 1 s to the leader and 1 s to the
  // follower; the first acceptable one comes so that it crosses after 6-8 s.
  const GeneratedRecording& g = Generated(1);
  const Design design = DesignFor(ScenarioKind::kDenseMerge);
  const Agent& merger = g.agents.at(g.merger_uid);
  EXPECT_NEAR(g.summary.merger_speed_at_start, 22.0, 0.5);
  EXPECT_GE(g.summary.merge_crossing_time, 6.0);
  EXPECT_LE(g.summary.merge_crossing_time, 8.0);
  EXPECT_GE(g.summary.lane_change_start_time, 5.0);
  int gaps_checked = 0;
  for (int f = g.start_frame; f <= g.start_frame + 5 * 25; ++f) {
    const double v = TruthAt(merger, f).v;
    for (const LoggedGap& gap :
         TargetLaneGaps(Location(), g.agents, g.merger_uid, f, Corridor::kRightMain)) {
      if (gap.front <= -40.0 || gap.rear >= 40.0) continue;
      ++gaps_checked;
      ASSERT_TRUE(std::isfinite(gap.front) && std::isfinite(gap.rear)) << "frame " << f;
      const double room = gap.front - gap.rear - merger.length;
      EXPECT_LT(room, 1.0 * v + 1.0 * gap.lag_v) << "frame " << f;
      EXPECT_FALSE(GapFitsMerger(gap, merger.length, v, design.lc_duration, false))
          << "frame " << f << ": room " << room << " m";
    }
  }
  EXPECT_GT(gaps_checked, 2 * 5 * 25);
}

TEST(SyntheticDataset, CommittedRecordingsReadBackConsistently) {
  const Lanelet2Map map = LoadLanelet2Map(MapPathIn(kDatasetRoot, Location().params()).string(),
                                          Location().params().utm_origin);
  for (int index = 0; index < 3; ++index) {
    const int id = Scenario(index).recording_id;
    const Recording rec = ReadRecording(kDatasetRoot / "data", id);
    ASSERT_GT(rec.tracks().size(), 0u);
    EXPECT_EQ(rec.meta().location_id, 7);
    EXPECT_EQ(rec.meta().frame_rate, 25.0);
    for (std::size_t t = 0; t < rec.tracks().size(); ++t) {
      const TrackMeta& meta = rec.tracks()[t];
      const RowRange range = rec.TrackRows(static_cast<int>(t));
      ASSERT_GT(range.size(), 0u);
      EXPECT_EQ(rec.rows().frame[range.begin], meta.initial_frame) << "track " << meta.track_id;
      EXPECT_EQ(rec.rows().frame[range.end - 1], meta.final_frame) << "track " << meta.track_id;
      EXPECT_EQ(static_cast<int>(range.size()), meta.num_frames);
    }
    std::set<std::int64_t> unknown;
    for (std::int64_t lanelet : rec.rows().lanelet_id.values) {
      if (map.lanelets.count(lanelet) == 0) unknown.insert(lanelet);
    }
    EXPECT_TRUE(unknown.empty()) << "recording " << id << ": " << unknown.size()
                                 << " lanelet ids not in the map";
  }
}

TEST(SyntheticDataset, ScenarioEgoTracksStartOnTheAccelerationLane) {
  const LocationParams& p = Location().params();
  const Lanelet2Map map = LoadLanelet2Map(MapPathIn(kDatasetRoot, p).string(), p.utm_origin);
  for (int index = 1; index <= 3; ++index) {
    const fs::path yaml = kScenarioDir / ("scenario" + std::to_string(index) + ".yaml");
    const merge::ScenarioSpec scenario = LoadScenario(yaml);
    EXPECT_EQ(scenario.recording_id, Scenario(index - 1).recording_id);
    const Recording rec = ReadRecording(scenario.dataset.files);
    const auto row = rec.StateAt(scenario.ego_track_id, scenario.start_frame);
    ASSERT_TRUE(row.has_value()) << yaml;
    ASSERT_EQ(row->lanelet_id.size(), 1u);
    const MapLanelet& lanelet = map.lanelet(row->lanelet_id[0]);
    EXPECT_EQ(TagOr(lanelet.tags, "onramp"), "yes") << yaml;
    // At the start of the acceleration lane: within its first 10 m.
    const SynthLanelet& first_accel =
        Location().LaneletAtStation(Corridor::kMerge, p.accel_start + 1);
    EXPECT_EQ(row->lanelet_id[0], first_accel.id) << yaml;
    EXPECT_LT(row->lon_lanelet_pos[0], 10.0) << yaml;
    // The target lanelet is on the right main lane beside it.
    const Road road = BuildRoad(map);
    const std::int64_t beside =
        Location().LaneletAtStation(Corridor::kRightMain, p.accel_start + 1).id;
    EXPECT_EQ(map.lanelet(beside).right_way, first_accel.left_way);
    EXPECT_EQ(road.LaneOfLanelet(scenario.target_lanelet_id), road.LaneOfLanelet(beside));
  }
}

TEST(SyntheticDataset, TheOpenGapScenarioTwoStaysAvailable) {
  // The scenario 2 of before issue 20, frozen with its recording; not in configs/paper.yaml.
  const ScenarioSpec spec = LoadScenario(kScenarioDir / "scenario2_open_gap.yaml");
  EXPECT_EQ(spec.name, "scenario2_open_gap");
  EXPECT_EQ(spec.ego_track_id, 18);
  const auto loaded = LoadedScenario::Load(spec);
  EXPECT_NEAR(loaded->initial_ego_state().v, 22.1, 0.2);
  EXPECT_EQ(ReadText(fs::path(MERGE_SOURCE_DIR) / "configs" / "paper.yaml").find("open_gap"),
            std::string::npos);
}

TEST(SyntheticDataset, CommittedFilesAreWhatTheGeneratorWrites) {
  const fs::path tmp = fs::temp_directory_path() / "merge_synthetic_exid_test";
  fs::remove_all(tmp);
  const SyntheticLocation& loc = Location();
  const fs::path map_rel = MapPathIn("", loc.params());
  WriteLanelet2Osm(loc, tmp / map_rel);
  EXPECT_EQ(ReadText(tmp / map_rel), ReadText(kDatasetRoot / map_rel))
      << "rerun generate_synthetic_exid --out data/exid_synthetic";
  for (int index = 0; index < 3; ++index) {
    const SyntheticScenario& spec = Scenario(index);
    const GeneratedRecording generated =
        Generated(index);
    WriteRecording(generated.recording, tmp / "data", spec.recording_id);
    const RecordingFiles fresh = RecordingFilesIn(tmp / "data", spec.recording_id);
    const RecordingFiles committed = RecordingFilesIn(kDatasetRoot / "data", spec.recording_id);
    EXPECT_EQ(ReadText(fresh.recording_meta), ReadText(committed.recording_meta));
    EXPECT_EQ(ReadText(fresh.tracks_meta), ReadText(committed.tracks_meta));
    EXPECT_TRUE(ReadText(fresh.tracks) == ReadText(committed.tracks))
        << "recording " << spec.recording_id << " differs from the generator's output";
    const std::string yaml = ScenarioYaml(loc, spec, generated, "../../data/exid_synthetic");
    EXPECT_EQ(yaml, ReadText(kScenarioDir / ("scenario" + std::to_string(index + 1) + ".yaml")));
  }
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace merge::synthetic
