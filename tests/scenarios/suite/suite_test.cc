// The scenario suite (scenarios/suite/suite.h) and its generator's location and traffic
// (scenarios/synthetic/location.h, suite_traffic.h): the locations cover what the suite
// promises, their maps read back as roads with the intended lanes, one recording regenerates to
// exactly the committed manifest's bytes, and tiers follow the documented points.

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "recordings/lanelet2/lanelet2_map.h"
#include "recordings/lanelet2/road_builder.h"
#include "utilities/seeds.h"
#include "scenarios/suite/suite.h"
#include "scenarios/synthetic/location.h"
#include "utilities/sampling.h"
#include "scenarios/synthetic/suite_traffic.h"

namespace merge::suite {
namespace {

namespace fs = std::filesystem;
using synthetic::Corridor;
using synthetic::LocationParams;
using synthetic::SyntheticLocation;

const fs::path kManifest = fs::path(MERGE_SOURCE_DIR) / "configs" / "suite" / "manifest.txt";

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("merge_suite_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Manifest lines of files whose path starts with `prefix`: path -> "HASH SIZE".
std::map<std::string, std::string> ManifestEntries(const std::string& text,
                                                   const std::string& prefix) {
  std::map<std::string, std::string> entries;
  std::istringstream in(text);
  std::string hash, size, path;
  while (in >> hash >> size >> path) {
    if (path.rfind(prefix, 0) == 0) entries[path] = hash + " " + size;
  }
  return entries;
}

TEST(SuiteLocationsTest, CoverTheLayoutsTheSuitePromises) {
  const std::vector<SuiteLocation>& locations = SuiteLocations();
  ASSERT_EQ(locations.size(), 8u);
  std::set<int> lane_counts;
  bool left = false, right = false, straight = false, exit = false;
  std::set<double> ramp_slopes;
  std::map<std::string, int> splits;
  for (const SuiteLocation& l : locations) {
    const LocationParams& p = l.params;
    const double parallel = p.taper_start - p.accel_start;
    const double taper = p.taper_end - p.taper_start;
    EXPECT_GE(parallel, 80.0) << p.location_name;
    EXPECT_LE(parallel, 300.0) << p.location_name;
    EXPECT_GE(taper, 40.0) << p.location_name;
    EXPECT_LE(taper, 80.0) << p.location_name;
    EXPECT_GE(p.lane_width, 3.5) << p.location_name;
    EXPECT_LE(p.lane_width, 3.75) << p.location_name;
    EXPECT_GE(std::abs(p.curve_radius), 500.0) << p.location_name;
    lane_counts.insert(p.num_main_lanes);
    left = left || (std::isfinite(p.curve_radius) && p.curve_radius > 0);
    right = right || p.curve_radius < 0;
    straight = straight || !std::isfinite(p.curve_radius);
    // Weaving: an exit starting within 200 m of the entry's taper end.
    exit = exit || (p.has_exit() && p.exit_start - p.taper_end <= 200.0);
    ramp_slopes.insert(std::round(100.0 * p.ramp_offset / (p.accel_start - p.ramp_start)));
    ++splits[l.split];
  }
  EXPECT_EQ(lane_counts, (std::set<int>{2, 3}));
  EXPECT_TRUE(left && right && straight && exit);
  EXPECT_GE(ramp_slopes.size(), 4u) << "ramps joining at different angles";
  EXPECT_EQ(splits["dev"], 4);
  EXPECT_EQ(splits["test"], 4);
  // The regimes as suite.h documents them.
  const std::vector<synthetic::TrafficRegime>& regimes = SuiteRegimes();
  ASSERT_EQ(regimes.size(), 4u);
  std::map<std::string, const synthetic::TrafficRegime*> by_name;
  for (const auto& r : regimes) {
    by_name[r.name] = &r;
    EXPECT_GE(r.ramp_flow, 400.0) << r.name;
    EXPECT_LE(r.ramp_flow, 700.0) << r.name;
  }
  ASSERT_EQ(by_name.size(), 4u);
  EXPECT_EQ(by_name.at("free")->lane_flow, 600.0);
  EXPECT_EQ(by_name.at("dense")->lane_flow, 1600.0);
  EXPECT_EQ(by_name.at("dense")->ramp_flow, 600.0);
  EXPECT_EQ(by_name.at("congested")->lane_flow, 1800.0);
  EXPECT_GT(by_name.at("congested")->bottleneck_speed, 0.0);
  EXPECT_EQ(by_name.at("congested")->bottleneck_speed -
                by_name.at("congested")->bottleneck_amplitude, 1.0);
  EXPECT_EQ(by_name.at("trucks")->truck_share, 0.18);
  EXPECT_EQ(by_name.at("trucks")->platoon_min, 2);
  EXPECT_EQ(by_name.at("trucks")->platoon_max, 4);
  EXPECT_EQ(SuiteRecordings().size(), locations.size() * regimes.size());
}

TEST(SuiteLocationsTest, MapsReadBackWithTheirLanes) {
  for (const SuiteLocation& l : SuiteLocations()) {
    const SyntheticLocation location(l.params);
    const Lanelet2Map map =
        ParseLanelet2Map(synthetic::Lanelet2OsmText(location), l.params.location_name,
                         l.params.utm_origin);
    const Road road = BuildRoad(map);
    int onramps = 0, offramps = 0;
    for (int i = 0; i < road.num_lanes(); ++i) {
      const LaneAttributes& attributes = road.attributes(i);
      if (attributes.is_onramp) {
        ++onramps;
        EXPECT_TRUE(attributes.ends) << l.params.location_name;
      }
      if (attributes.is_offramp) ++offramps;
    }
    EXPECT_EQ(onramps, 1) << l.params.location_name;
    EXPECT_EQ(offramps, l.params.has_exit() ? 1 : 0) << l.params.location_name;
    // Main lanes, the ramp, the shoulders (one upstream, one downstream) and the exit.
    const int expected = l.params.num_main_lanes + 1 + 2 + (l.params.has_exit() ? 1 : 0);
    EXPECT_EQ(road.num_lanes(), expected) << l.params.location_name;
    if (!location.Has(Corridor::kExit)) {
      EXPECT_THROW(location.lane(Corridor::kExit), std::out_of_range) << l.params.location_name;
    }
    // The right main lane's centre, half a lane left of the reference line, is shorter by
    // (lane_width / 2) x the angle turned (longer in a right curve).
    const Lane& right = location.lane(Corridor::kRightMain);
    const double turned = location.ReferenceHeading(l.params.road_length) -
                          location.ReferenceHeading(0.0);
    EXPECT_NEAR(right.length(), l.params.road_length - 0.5 * l.params.lane_width * turned, 0.3)
        << l.params.location_name;
  }
}

TEST(SuiteLocationsTest, CurvesTurnTheRequestedWay) {
  LocationParams p = SuiteLocations()[0].params;
  for (const double radius : {800.0, -800.0}) {
    p.curve_radius = radius;
    const SyntheticLocation location(p);
    const double turned = location.ReferenceHeading(p.road_length) - p.start_heading;
    EXPECT_GT(turned * radius, 0.0) << "radius " << radius;
    EXPECT_NEAR(location.ReferenceCurvature(0.5 * (p.curve_full + p.curve_out)), 1.0 / radius,
                1e-12);
  }
  p.curve_radius = 100.0 - 1.0;
  EXPECT_THROW(SyntheticLocation{p}, std::invalid_argument);
}

TEST(SuiteGenerationTest, OneRecordingIsWhatTheCommittedManifestSays) {
  // Recording 114: the weaving location in stop-and-go (mergers, exits, waves, waiting at the
  // lane's end). Its files and every map must hash as the committed manifest lists them.
  const fs::path root = TempDir("one_recording");
  const fs::path dataset = root / "dataset";
  WriteSuiteMaps(dataset);
  SuiteRecording spec;
  for (const SuiteRecording& r : SuiteRecordings()) {
    if (r.recording_id == 114) spec = r;
  }
  ASSERT_EQ(spec.recording_id, 114);
  const GeneratedSuiteRecording generated = GenerateSuiteRecording(spec, dataset);
  EXPECT_GT(generated.mergers, 5);
  EXPECT_GT(generated.lane_changes, 3);
  EXPECT_FALSE(generated.mined.merges.empty());
  const std::string manifest = ReadText(kManifest);
  ASSERT_FALSE(manifest.empty()) << kManifest;
  std::map<std::string, std::string> expected = ManifestEntries(manifest, "dataset/maps/");
  for (const auto& [path, value] : ManifestEntries(manifest, "dataset/data/114_")) {
    expected[path] = value;
  }
  ASSERT_EQ(expected.size(), SuiteLocations().size() + 3);
  for (const auto& [path, value] : expected) {
    const fs::path file = root / path;
    ASSERT_TRUE(fs::exists(file)) << path;
    const std::string actual = fmt::format("{:016x} {}", HashFile(file), fs::file_size(file));
    EXPECT_EQ(actual, value) << path;
  }
  fs::remove_all(root);
}

TEST(SuiteGenerationTest, MergersTakeTheFirstGapTheirRuleAccepts) {
  // One 60 s recording per regime: every human merger that changes lanes fails its rule on the
  // gap alongside (found from the logged true states) at every frame it could have started,
  // and passes it at the frame it starts.
  using synthetic::Corridor;
  std::set<int> regimes_done;
  int mergers_checked = 0;
  for (const SuiteRecording& spec : SuiteRecordings()) {
    if (!regimes_done.insert(spec.regime).second) continue;
    const synthetic::SyntheticLocation location(SuiteLocations()[spec.location].params);
    const synthetic::TrafficRegime& regime = SuiteRegimes()[spec.regime];
    synthetic::SuiteRecordingParams params;
    params.recording_id = spec.recording_id;
    params.duration = 60.0;
    std::mt19937_64 rng = sampling::AttemptGenerator(20261221, spec.recording_id, 0);
    synthetic::SuiteTraffic traffic(location, regime, params, rng);
    traffic.Run();
    const std::vector<synthetic::Agent>& agents = traffic.agents();
    const synthetic::LocationParams& lp = location.params();
    for (const synthetic::MergerRecord& record : traffic.mergers()) {
      if (record.lc_start_time < 0.0) continue;
      const synthetic::Agent& m = agents.at(record.uid);
      const int lc_frame = static_cast<int>(std::llround(record.lc_start_time * params.frame_rate));
      int frames_checked = 0;
      for (const synthetic::Truth& tr : m.log) {
        if (tr.frame > lc_frame) break;
        if (tr.lane != Corridor::kMerge || tr.in_lc || tr.s < lp.accel_start + 5.0 ||
            !traffic.MayStartChange(tr.s, tr.v, m.length, m.drv.lc_duration)) {
          EXPECT_NE(tr.frame, lc_frame) << "merger " << record.uid;
          continue;
        }
        const std::vector<synthetic::LoggedGap> gaps =
            synthetic::TargetLaneGaps(location, agents, record.uid, tr.frame, Corridor::kRightMain);
        const auto alongside = std::find_if(
            gaps.begin(), gaps.end(), [](const synthetic::LoggedGap& g) { return g.alongside; });
        ASSERT_NE(alongside, gaps.end());
        const IdmParams& follower =
            alongside->lag_uid >= 0 ? agents.at(alongside->lag_uid).drv.idm : m.drv.idm;
        const bool accepted = synthetic::SuiteTraffic::AcceptsGap(
            traffic.traits(record.uid), traffic.Urgency(tr.s), tr.v, alongside->view, m.drv.idm,
            follower);
        EXPECT_EQ(accepted, tr.frame == lc_frame)
            << regime.name << " merger " << record.uid << " frame " << tr.frame << ": lead gap "
            << alongside->view.lead_gap << " m, lag gap " << alongside->view.lag_gap << " m";
        ++frames_checked;
      }
      EXPECT_GT(frames_checked, 0) << "merger " << record.uid;
      ++mergers_checked;
    }
  }
  EXPECT_EQ(regimes_done.size(), SuiteRegimes().size());
  EXPECT_GT(mergers_checked, 10);
}

TEST(SuiteGenerationTest, ManifestComparisonNamesEveryDifference) {
  const fs::path root = TempDir("manifest");
  std::ofstream(root / "a.txt") << "alpha";
  fs::create_directories(root / "sub");
  std::ofstream(root / "sub" / "b.txt") << "beta";
  const std::string manifest = ManifestText(root);
  EXPECT_NE(manifest.find("sub/b.txt"), std::string::npos);
  EXPECT_TRUE(CompareManifest(manifest, root).empty());
  std::ofstream(root / "a.txt") << "alphA";
  std::ofstream(root / "c.txt") << "new";
  fs::remove(root / "sub" / "b.txt");
  const std::vector<std::string> differences = CompareManifest(manifest, root);
  ASSERT_EQ(differences.size(), 3u);
  std::string all;
  for (const std::string& d : differences) all += d + "\n";
  EXPECT_NE(all.find("a.txt: "), std::string::npos) << all;
  EXPECT_NE(all.find("sub/b.txt: missing"), std::string::npos) << all;
  EXPECT_NE(all.find("c.txt: not in the manifest"), std::string::npos) << all;
  // A cache whose BUILT names the manifest is used as it is (nothing is generated).
  const fs::path manifest_file = root / "expected.txt";
  std::ofstream(manifest_file) << manifest;
  std::ofstream(root / "BUILT") << fmt::format("{:016x}\n", StableHash(manifest));
  EnsureSuite(root, manifest_file);
  EXPECT_FALSE(fs::exists(root / "dataset"));
  fs::remove_all(root);
  fs::remove(root.string() + ".lock");
}

mining::MergeRecord Merge(double density, double front, double rear, double accel_left,
                          double parallel, double target_speed, double ego_speed) {
  mining::MergeRecord m;
  m.density_veh_per_km = density;
  m.front_gap_m = front;
  m.rear_gap_m = rear;
  m.accel_left_at_merge_m = accel_left;
  m.accel_lane_parallel_m = parallel;
  m.target_lane_mean_speed_mps = target_speed;
  m.ego_speed_mps = ego_speed;
  return m;
}

TEST(SuiteDifficultyTest, PointsAndTiersFollowTheDocumentedThresholds) {
  // Free road, open gaps, most of the lane left, matched speed: 0 points.
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 90, 200, 250, 25, 24)).points, 0);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 90, 200, 250, 25, 24)).tier, "easy");
  // Each feature at its first and second threshold.
  EXPECT_EQ(SuiteDifficulty(Merge(20, 80, 90, 200, 250, 25, 24)).points, 1);
  EXPECT_EQ(SuiteDifficulty(Merge(40, 80, 90, 200, 250, 25, 24)).points, 2);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 24.9, 90, 200, 250, 25, 24)).points, 1);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 11.9, 200, 250, 25, 24)).points, 2);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 90, 124, 250, 25, 24)).points, 1);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 90, -1, 250, 25, 24)).points, 2);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 90, 200, 250, 29, 25)).points, 1);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 90, 200, 250, 17, 25)).points, 2);
  // Exactly at a threshold: the documented side (>= for density and speed difference, < for the
  // gap and the lane left).
  EXPECT_EQ(SuiteDifficulty(Merge(19.999, 80, 90, 200, 250, 25, 24)).points, 0);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 25, 12, 200, 250, 25, 24)).points, 1);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 90, 125, 250, 25, 24)).points, 0);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 90, 0, 250, 25, 24)).points, 1);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 90, 200, 250, 28, 24)).points, 1);
  EXPECT_EQ(SuiteDifficulty(Merge(5, 80, 90, 200, 250, 32, 24)).points, 2);
  // Tiers: 0-2 easy, 3-4 medium, 5+ hard.
  EXPECT_EQ(SuiteDifficulty(Merge(40, 80, 90, 200, 250, 25, 24)).tier, "easy");     // 2
  EXPECT_EQ(SuiteDifficulty(Merge(40, 20, 90, 200, 250, 25, 24)).tier, "medium");   // 3
  EXPECT_EQ(SuiteDifficulty(Merge(40, 10, 90, 200, 250, 25, 24)).tier, "medium");   // 4
  EXPECT_EQ(SuiteDifficulty(Merge(40, 10, 90, 100, 250, 25, 24)).tier, "hard");     // 5
  // No leader / follower: that gap gives no points.
  mining::MergeRecord open = Merge(5, 80, 90, 200, 250, 25, 24);
  open.front_gap_m.reset();
  open.rear_gap_m.reset();
  open.target_lane_mean_speed_mps.reset();
  EXPECT_EQ(SuiteDifficulty(open).points, 0);
}

}  // namespace
}  // namespace merge::suite
