// The drivers calibrated to their own recording (simulation/driver_calibration.h): the fit on a
// shipped recording, its cache file, bad tracks, and reactive traffic driven by it.
#include "simulation/driver_calibration.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "recordings/exid/exid_recording.h"
#include "recordings/lanelet2/road_builder.h"
#include "simulation/simulator.h"
#include "tests/common/shipped_scenarios.h"

namespace merge {
namespace {

const std::filesystem::path kSource(MERGE_SOURCE_DIR);

struct Input {
  DatasetRecording dataset;
  Recording recording;
  Road road;
};

// The shipped recording of the paper's dense scenario (scenario 2).
const Input& Shipped() {
  static const Input input = [] {
    Input in;
    in.dataset = LocateRecording(kSource / "data" / "exid_synthetic", 94);
    in.recording = ReadRecording(in.dataset.files);
    in.road = LoadRoad(in.dataset.map.string(), in.dataset.meta.x_utm_origin,
                       in.dataset.meta.y_utm_origin)
                  .road;
    return in;
  }();
  return input;
}

const DriverCalibration& ShippedCalibration() {
  static const DriverCalibration calibration =
      CalibrateDrivers(Shipped().recording, Shipped().road);
  return calibration;
}

TEST(DriverCalibrationTest, FitsTheShippedRecordingsTracksClosely) {
  const DriverCalibration& calibration = ShippedCalibration();
  ASSERT_EQ(calibration.drivers.size(), Shipped().recording.tracks().size());
  EXPECT_TRUE(std::is_sorted(calibration.drivers.begin(), calibration.drivers.end(),
                             [](const CalibratedDriver& a, const CalibratedDriver& b) {
                               return a.track_id < b.track_id;
                             }));
  std::vector<double> rmse;
  for (const CalibratedDriver& d : calibration.drivers) {
    if (!d.fitted()) continue;
    EXPECT_TRUE(d.idm.IsValid()) << d.track_id;
    EXPECT_GE(d.reaction_delay, 0.0);
    EXPECT_LE(d.reaction_delay, 1.0 + 1e-9);
    EXPECT_EQ(d.residual.size(), static_cast<std::size_t>(d.frames));
    rmse.push_back(d.position_rmse);
  }
  ASSERT_GE(rmse.size(), calibration.drivers.size() * 9 / 10);
  std::sort(rmse.begin(), rmse.end());
  // Fitted on spacing, every 10 s from the record: the median vehicle within a metre.
  EXPECT_LT(rmse[rmse.size() / 2], 1.0);
  // Deterministic: the same inputs give the same fit.
  const DriverCalibration again = CalibrateDrivers(Shipped().recording, Shipped().road);
  ASSERT_EQ(again.drivers.size(), calibration.drivers.size());
  for (std::size_t i = 0; i < again.drivers.size(); ++i) {
    EXPECT_EQ(again.drivers[i].idm.v_des, calibration.drivers[i].idm.v_des);
    EXPECT_EQ(again.drivers[i].residual, calibration.drivers[i].residual);
  }
}

TEST(DriverCalibrationTest, TheCacheFileReadsBackExactly) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("calibration_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  WriteCalibrationCsv(ShippedCalibration(), dir / "c.csv");
  const DriverCalibration read = ReadCalibrationCsv(dir / "c.csv");
  ASSERT_EQ(read.drivers.size(), ShippedCalibration().drivers.size());
  for (std::size_t i = 0; i < read.drivers.size(); ++i) {
    const CalibratedDriver& a = read.drivers[i];
    const CalibratedDriver& b = ShippedCalibration().drivers[i];
    EXPECT_EQ(a.track_id, b.track_id);
    EXPECT_EQ(a.status, b.status);
    EXPECT_EQ(a.idm.v_des, b.idm.v_des);
    EXPECT_EQ(a.idm.tau, b.idm.tau);
    EXPECT_EQ(a.idm.a_min, b.idm.a_min);
    EXPECT_EQ(a.reaction_delay, b.reaction_delay);
    ASSERT_EQ(a.lane_changes.size(), b.lane_changes.size());
    for (std::size_t c = 0; c < a.lane_changes.size(); ++c) {
      EXPECT_EQ(a.lane_changes[c].start_frame, b.lane_changes[c].start_frame);
      EXPECT_EQ(a.lane_changes[c].to_lane, b.lane_changes[c].to_lane);
      EXPECT_EQ(a.lane_changes[c].duration, b.lane_changes[c].duration);
    }
  }
  // A damaged file is one clear error naming the file and the line.
  std::ofstream(dir / "bad.csv") << "recording_id,track_id\n";
  EXPECT_THROW(ReadCalibrationCsv(dir / "bad.csv"), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(DriverCalibrationTest, AnErraticOrShortTrackKeepsTheDrawnDriverWithoutAnException) {
  const Recording& shipped = Shipped().recording;
  TrackColumns rows = shipped.rows();
  // The longest track jumps 30 m sideways for one frame.
  int longest = 0;
  for (int t = 0; t < static_cast<int>(shipped.tracks().size()); ++t) {
    if (shipped.TrackRows(t).size() > shipped.TrackRows(longest).size()) longest = t;
  }
  const RowRange range = shipped.TrackRows(longest);
  rows.x_center[range.begin + range.size() / 2] += 30.0;
  const Recording broken(shipped.meta(), shipped.tracks(), rows, shipped.has_odr_columns());
  const DriverCalibration calibration = CalibrateDrivers(broken, Shipped().road);
  const CalibratedDriver* erratic = calibration.Find(shipped.tracks()[longest].track_id);
  ASSERT_NE(erratic, nullptr);
  EXPECT_EQ(erratic->status, CalibrationStatus::kErratic);
  CalibrationSettings strict;
  strict.min_duration_s = 1e6;
  const DriverCalibration none = CalibrateDrivers(shipped, Shipped().road, strict);
  EXPECT_EQ(none.num_fitted(), 0);
  EXPECT_EQ(none.drivers.front().status, CalibrationStatus::kTooShort);
}

// With the recorded human as the ego, calibrated reactive traffic starts as the recording and
// stays close to it; drawn drivers drift away from it.
TEST(DriverCalibrationTest, CalibratedReactiveTrafficStaysCloserToTheRecordThanDrawn) {
  const auto scenario = testing::LoadShippedScenario(2);
  ASSERT_NE(scenario->calibration(), nullptr);
  SimulationSettings settings;
  settings.replay_recorded_ego = true;
  settings.traffic.mode = TrafficMode::kReactive;
  settings.traffic_seed = 3;
  const SimulationTrace calibrated = RunClosedLoop(*scenario, settings, Controller(), 1);
  settings.traffic.drivers = TrafficDrivers::kDrawn;
  const SimulationTrace drawn = RunClosedLoop(*scenario, settings, Controller(), 1);
  const auto ade = [](const SimulationTrace& t, int h) {
    return t.displacement_sum[h] / static_cast<double>(std::max(1L, t.displacement_count[h]));
  };
  EXPECT_GT(calibrated.displacement_count[0], 0);
  EXPECT_LT(ade(calibrated, 1), 0.5);  // first 5 s
  EXPECT_LT(ade(calibrated, 0), ade(drawn, 0));
  EXPECT_TRUE(calibrated.collisions.empty());
  EXPECT_TRUE(calibrated.traffic_collisions.empty());
  EXPECT_EQ(drawn.traffic_planned_changes, 0);
}

// A scenario loaded without its calibration cannot run calibrated traffic: one clear error.
TEST(DriverCalibrationTest, CalibratedTrafficWithoutTheCalibrationIsAClearError) {
  const auto scenario =
      LoadedScenario::Load(LoadScenario(kSource / "configs" / "scenarios" / "scenario2.yaml"));
  EXPECT_EQ(scenario->calibration(), nullptr);
  SimulationSettings settings;
  settings.traffic.mode = TrafficMode::kReactive;
  settings.replay_recorded_ego = true;
  EXPECT_THROW(RunClosedLoop(*scenario, settings, Controller(), 1), std::invalid_argument);
  settings.traffic.drivers = TrafficDrivers::kDrawn;
  EXPECT_NO_THROW(RunClosedLoop(*scenario, settings, Controller(), 1));
}

}  // namespace
}  // namespace merge
