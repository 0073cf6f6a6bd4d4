// The reactive traffic model (simulation/traffic_model.h) on a straight two-lane road built in the
// test: a follower brakes for an ego that cuts in (and not for one that keeps its lane), a fast
// driver overtakes a slow one with a smooth minimum-jerk lane change, drivers are drawn
// reproducibly from the configured distributions, overlapping vehicles are found, and the
// settings read strictly from YAML, also as a scenario's `traffic` override.
#include "simulation/traffic_model.h"
#include "tests/common/straight_road.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "scenarios/scenario.h"
#include "simulation/driver_calibration.h"

namespace merge {
namespace {

constexpr double kDt = 0.04;
constexpr double kWidth = 3.75;
constexpr double kLength = 1000.0;

// Lane 0 (right) has its centreline at y = 0, lane 1 (left) at y = kWidth; p = x.
Road StraightRoad() { return testing::StraightTwoLaneRoad(kLength, kWidth); }

AgentSample Car(int track_id, int lane, double x, double v) {
  AgentSample s;
  s.track_id = track_id;
  s.x = x;
  s.y = lane * kWidth;
  s.vx = v;
  s.length = 4.5;
  s.width = 1.9;
  s.lane = lane;
  s.p = x;
  return s;
}

// Deterministic drivers: every distribution collapsed onto its mean.
TrafficSettings DeterministicReactive() {
  TrafficSettings settings;
  settings.mode = TrafficMode::kReactive;
  settings.desired_speed_factor = {1.0, 0.0, 1.0, 1.0};
  settings.time_headway = {1.2, 0.0, 1.2, 1.2};
  settings.politeness = {0.3, 0.0, 0.3, 0.3};
  settings.lane_change_duration = {4.5, 0.0, 4.5, 4.5};
  return settings;
}

const AgentSample* Find(const std::vector<AgentSample>& agents, int track_id) {
  for (const AgentSample& a : agents) {
    if (a.track_id == track_id) return &a;
  }
  return nullptr;
}

// The ego moved by hand on the straight road: speed v, heading offset dtheta until it reaches the
// centre of lane 0 (when steering right), then straight.
struct HandEgo {
  EgoSample sample;
  void Step(double dtheta) {
    const double heading = sample.y > 0.0 ? dtheta : 0.0;
    sample.x += sample.v * std::cos(heading) * kDt;
    sample.y = std::max(0.0, sample.y + sample.v * std::sin(heading) * kDt);
    sample.t += kDt;
    sample.lane = sample.y > 0.5 * kWidth ? 1 : 0;
    sample.p = sample.x;
    sample.d = sample.y - sample.lane * kWidth;
    sample.heading = heading;
    sample.dtheta = sample.y > 0.0 ? heading : 0.0;
  }
};

struct CutInResult {
  double min_accel = 0.0;
  bool followed_ego = false;
  bool followed_before_crossing = false;
  double min_gap = 1e9;
};

CutInResult RunCutIn(double dtheta) {
  const Road road = StraightRoad();
  const std::unordered_map<int, double> mean_speeds{{1, 25.0}};
  TrafficSettings settings = DeterministicReactive();
  settings.threshold = 100.0;  // no lane changes: the follower must brake, not evade
  TrafficModel model(road, kDt, settings, 42, &mean_speeds);
  const std::vector<AgentSample> recorded{Car(1, 0, 100.0, 25.0)};
  HandEgo ego;
  ego.sample = EgoSample{0.0, 140.0, kWidth, 0.0, 24.0, 0.0, 0.0, 1, 140.0, 0.0, 4.5, 2.0};
  std::vector<AgentSample> agents;
  model.Start(recorded, &ego.sample, &agents);
  CutInResult result;
  for (int k = 0; k < 150; ++k) {
    const EgoSample now = ego.sample;
    ego.Step(dtheta);
    model.Step(recorded, &now, &agents);
    const AgentSample* follower = Find(agents, 1);
    EXPECT_NE(follower, nullptr);
    if (follower == nullptr) break;
    EXPECT_TRUE(follower->reactive);
    EXPECT_EQ(follower->lane, 0);
    result.min_accel = std::min(result.min_accel, follower->lon_accel);
    if (follower->follows_ego) {
      result.followed_ego = true;
      if (now.lane == 1) result.followed_before_crossing = true;
    }
    result.min_gap = std::min(result.min_gap, ego.sample.x - follower->x - 4.5);
  }
  return result;
}

TEST(TrafficModelTest, FollowerBrakesForAnEgoThatCutsIn) {
  const CutInResult cut_in = RunCutIn(-0.04);
  EXPECT_TRUE(cut_in.followed_ego);
  // It reacts as the ego starts to cut in (cut_in_anticipation), before the ego's lane switches.
  EXPECT_TRUE(cut_in.followed_before_crossing);
  EXPECT_LT(cut_in.min_accel, -1.0);
  EXPECT_GT(cut_in.min_gap, 2.0);

  // The same ego keeping its lane: the follower cruises at its desired speed.
  const CutInResult keep = RunCutIn(0.0);
  EXPECT_FALSE(keep.followed_ego);
  EXPECT_GT(keep.min_accel, -0.05);
}

TEST(TrafficModelTest, OvertakesASlowLeaderWithASmoothLaneChange) {
  const Road road = StraightRoad();
  const std::unordered_map<int, double> mean_speeds{{1, 30.0}, {2, 20.0}};
  TrafficSettings settings = DeterministicReactive();
  // Symmetric MOBIL without politeness: the fast driver overtakes (a polite slow one would make
  // room by moving left itself) and does not change back within the test.
  settings.keep_right_bias = 0.0;
  settings.politeness = {0.0, 0.0, 0.0, 0.0};
  TrafficModel model(road, kDt, settings, 7, &mean_speeds);
  const std::vector<AgentSample> recorded{Car(1, 0, 100.0, 28.0), Car(2, 0, 170.0, 20.0)};
  std::vector<AgentSample> agents;
  model.Start(recorded, nullptr, &agents);
  std::vector<double> y;
  for (int k = 0; k < 300; ++k) {
    model.Step(recorded, nullptr, &agents);
    const AgentSample* fast = Find(agents, 1);
    const AgentSample* slow = Find(agents, 2);
    ASSERT_NE(fast, nullptr);
    ASSERT_NE(slow, nullptr);
    EXPECT_TRUE(OverlappingTrafficPairs(agents).empty()) << "step " << k;
    y.push_back(fast->y);
    EXPECT_EQ(slow->lane, 0);
  }
  EXPECT_EQ(model.lane_changes_started(), 1);
  EXPECT_EQ(model.lane_changes_aborted(), 0);
  // Ends centred in lane 1, moving monotonically, over the driver's duration.
  EXPECT_NEAR(y.back(), kWidth, 1e-6);
  std::size_t first = 0, last = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (k > 0) {
      EXPECT_GE(y[k], y[k - 1] - 1e-9);
    }
    if (first == 0 && y[k] > 1e-6) first = k;
    if (last == 0 && y[k] >= kWidth - 1e-6) last = k;
  }
  ASSERT_GT(first, 0u);
  EXPECT_NEAR((last - first + 1) * kDt, 4.5, 2 * kDt);
  // Minimum-jerk profile over 4.5 s across 3.75 m: peak lateral acceleration 5.77 h / T^2.
  double max_lateral_accel = 0.0;
  for (std::size_t k = 1; k + 1 < y.size(); ++k) {
    max_lateral_accel =
        std::max(max_lateral_accel, std::abs(y[k + 1] - 2 * y[k] + y[k - 1]) / (kDt * kDt));
  }
  EXPECT_NEAR(max_lateral_accel, 5.7735 * kWidth / (4.5 * 4.5), 0.05);
}

TEST(TrafficModelTest, AnEntryWaitsUntilItCanStopBehindAQueue) {
  // A queue stands 10 m into the road; a recorded car enters behind it at 8 m/s. It must not
  // appear 2 m behind the queue's end at that speed (it could not stop): it waits at the entry
  // until there is room to shed its speed, and nobody overlaps.
  const Road road = StraightRoad();
  const std::unordered_map<int, double> mean_speeds{{1, 0.5}, {2, 8.0}};
  TrafficModel model(road, kDt, DeterministicReactive(), 7, &mean_speeds);
  const std::vector<AgentSample> first{Car(1, 0, 10.0, 0.0)};
  std::vector<AgentSample> with_entry = first;
  with_entry.push_back(Car(2, 0, 3.0, 8.0));
  std::vector<AgentSample> agents;
  model.Start(first, nullptr, &agents);
  bool entered_fast = false;
  for (int k = 0; k < 250; ++k) {
    model.Step(k < 5 ? first : with_entry, nullptr, &agents);
    EXPECT_TRUE(OverlappingTrafficPairs(agents).empty()) << "step " << k;
    const AgentSample* entry = Find(agents, 2);
    const AgentSample* queue = Find(agents, 1);
    if (entry != nullptr && queue != nullptr && queue->x - entry->x < 10.0 && entry->vx > 6.0) {
      entered_fast = true;
    }
  }
  EXPECT_FALSE(entered_fast);
}

TEST(TrafficModelTest, HybridEntryWaitsBehindAModelDrivenQueue) {
  // Hybrid: the ego beside a standing car switches it to the model. A recorded car entering
  // behind it at 8 m/s would be replayed into it (its recording does not know the model's
  // queue); it waits at the entry instead, and nobody overlaps.
  const Road road = StraightRoad();
  const std::unordered_map<int, double> mean_speeds{{1, 0.5}, {2, 8.0}};
  TrafficSettings settings = DeterministicReactive();
  settings.mode = TrafficMode::kHybrid;
  TrafficModel model(road, kDt, settings, 7, &mean_speeds);
  EgoSample ego{0.0, 15.0, kWidth, 0.0, 0.0, 0.0, 0.0, 1, 15.0, 0.0, 4.5, 2.0};
  std::vector<AgentSample> agents;
  model.Start({Car(1, 0, 10.0, 0.0)}, &ego, &agents);
  for (int k = 0; k < 100; ++k) {
    std::vector<AgentSample> recorded{Car(1, 0, 10.0, 0.0)};
    if (k >= 5) recorded.push_back(Car(2, 0, 3.0 + 8.0 * (k - 5) * kDt, 8.0));
    model.Step(recorded, &ego, &agents);
    EXPECT_TRUE(OverlappingTrafficPairs(agents).empty()) << "step " << k;
  }
  ASSERT_NE(Find(agents, 1), nullptr);
  EXPECT_TRUE(Find(agents, 1)->reactive);
}

TEST(TrafficModelTest, TheOverlapGuardStopsAFollowerThatCannotBrakeInTime) {
  // A car at 25 m/s 2.5 m behind a standing one: IDM clamped to 8 m/s^2 needs 39 m to stop. The
  // guard shortens its steps so that it stops behind the standing car, never in it.
  const Road road = StraightRoad();
  const std::unordered_map<int, double> mean_speeds{{1, 0.5}, {2, 25.0}};
  TrafficModel model(road, kDt, DeterministicReactive(), 7, &mean_speeds);
  const std::vector<AgentSample> recorded{Car(1, 0, 100.0, 0.0), Car(2, 0, 93.0, 25.0)};
  std::vector<AgentSample> agents;
  model.Start(recorded, nullptr, &agents);
  for (int k = 0; k < 100; ++k) {
    model.Step(recorded, nullptr, &agents);
    ASSERT_TRUE(OverlappingTrafficPairs(agents).empty()) << "step " << k;
  }
  EXPECT_GT(model.guard_interventions(), 0);
  EXPECT_EQ(model.unresolved_overlaps(), 0);
  const AgentSample* follower = Find(agents, 2);
  const AgentSample* leader = Find(agents, 1);
  ASSERT_NE(follower, nullptr);
  ASSERT_NE(leader, nullptr);
  EXPECT_LT(std::hypot(follower->vx, follower->vy), 1.0);
  EXPECT_LT(follower->x, leader->x - 4.5);
}

TEST(TrafficModelTest, TheOverlapGuardHandsAReplayedVehicleToItsModelBeforeItDrivesIntoOne) {
  // Hybrid: the ego standing just ahead of a standing car switches it to the model (the ego is
  // its leader); a replayed car whose recording drives through that spot at 10 m/s, never near
  // enough to the ego to switch, is handed to its model by the guard before it would overlap.
  const Road road = StraightRoad();
  const std::unordered_map<int, double> mean_speeds{{1, 0.5}, {3, 10.0}};
  TrafficSettings settings = DeterministicReactive();
  settings.mode = TrafficMode::kHybrid;
  settings.interaction_distance = 5.0;
  settings.cascade_deviation = 100.0;  // no cascade: the guard alone
  TrafficModel model(road, kDt, settings, 7, &mean_speeds);
  EgoSample ego{0.0, 206.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 206.5, 0.0, 4.5, 2.0};
  std::vector<AgentSample> agents;
  model.Start({Car(1, 0, 200.0, 0.0), Car(3, 0, 150.0, 10.0)}, &ego, &agents);
  ASSERT_TRUE(Find(agents, 1)->reactive);
  ASSERT_FALSE(Find(agents, 3)->reactive);
  for (int k = 0; k < 150; ++k) {
    const double x3 = 150.0 + 10.0 * (k + 1) * kDt;
    model.Step({Car(1, 0, 200.0, 0.0), Car(3, 0, x3, 10.0)}, &ego, &agents);
    ASSERT_TRUE(OverlappingTrafficPairs(agents).empty()) << "step " << k;
  }
  EXPECT_EQ(model.guard_takeovers(), 1);
  ASSERT_NE(Find(agents, 3), nullptr);
  EXPECT_TRUE(Find(agents, 3)->reactive);
  EXPECT_LT(Find(agents, 3)->x, 200.0 - 4.5);
}

TEST(TrafficModelTest, HybridIgnoresAnEgoOnTheRecordedPathOfTheVehicleItReplaced) {
  // The same ego beside the standing car, but where the recording has the replaced vehicle: the
  // ego's presence changes nothing, so the car keeps replaying; off its record, it switches.
  const Road road = StraightRoad();
  const std::unordered_map<int, double> mean_speeds{{1, 0.5}};
  TrafficSettings settings = DeterministicReactive();
  settings.mode = TrafficMode::kHybrid;
  TrafficModel model(road, kDt, settings, 7, &mean_speeds);
  EgoSample ego{0.0, 205.0, kWidth, 0.0, 0.0, 0.0, 0.0, 1, 205.0, 0.0, 4.5, 2.0};
  AgentSample replaced = Car(9, 1, 205.5, 0.0);
  std::vector<AgentSample> agents;
  model.Start({Car(1, 0, 200.0, 0.0)}, &ego, &agents, &replaced);
  EXPECT_FALSE(Find(agents, 1)->reactive);
  model.Step({Car(1, 0, 200.0, 0.0)}, &ego, &agents, &replaced);
  EXPECT_FALSE(Find(agents, 1)->reactive);
  replaced.x = 230.0;  // the ego is 25 m from where the recording has the vehicle it replaced
  model.Step({Car(1, 0, 200.0, 0.0)}, &ego, &agents, &replaced);
  EXPECT_TRUE(Find(agents, 1)->reactive);
}

TEST(TrafficModelTest, DriversAreDrawnReproduciblyFromTheDistributions) {
  TrafficSettings settings;
  const TrafficDriver a = DrawTrafficDriver(settings, 25.0, 99, 3);
  const TrafficDriver b = DrawTrafficDriver(settings, 25.0, 99, 3);
  EXPECT_EQ(a.idm.v_des, b.idm.v_des);
  EXPECT_EQ(a.idm.tau, b.idm.tau);
  EXPECT_EQ(a.mobil.politeness, b.mobil.politeness);
  EXPECT_EQ(a.lane_change_duration, b.lane_change_duration);
  EXPECT_NE(DrawTrafficDriver(settings, 25.0, 100, 3).idm.v_des, a.idm.v_des);
  EXPECT_NE(DrawTrafficDriver(settings, 25.0, 99, 4).idm.v_des, a.idm.v_des);
  EXPECT_DOUBLE_EQ(a.idm.v_des, 25.0 * a.desired_speed_factor);

  // Sample moments of 4000 drivers and the clamps.
  double sum = 0.0, sum_sq = 0.0;
  const int n = 4000;
  for (int track = 0; track < n; ++track) {
    const TrafficDriver d = DrawTrafficDriver(settings, 20.0, 5, track);
    sum += d.desired_speed_factor;
    sum_sq += d.desired_speed_factor * d.desired_speed_factor;
    EXPECT_GE(d.idm.tau, settings.time_headway.min);
    EXPECT_LE(d.idm.tau, settings.time_headway.max);
    EXPECT_GE(d.mobil.politeness, settings.politeness.min);
    EXPECT_LE(d.lane_change_duration, settings.lane_change_duration.max);
    EXPECT_TRUE(d.idm.IsValid());
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, settings.desired_speed_factor.mean, 0.005);
  EXPECT_NEAR(std::sqrt(sum_sq / n - mean * mean), settings.desired_speed_factor.sd, 0.005);
}

// A calibrated driver whose fit is too slow (v_des 23 m/s where its record drives 25 m/s) on a
// free road, with an ego ahead in its lane or not.
struct TrackingRun {
  double final_error = 0.0;  // recorded minus simulated position at the end [m]
  double min_gap = 1e9;      // bumper gap to the ego [m]
};

TrackingRun RunRecordTracking(double record_tracking, bool ego_ahead) {
  const Road road = StraightRoad();
  TrafficSettings settings = DeterministicReactive();
  settings.record_tracking = record_tracking;
  settings.threshold = 100.0;  // no lane changes
  DriverCalibration calibration;
  CalibratedDriver fit;
  fit.track_id = 1;
  fit.idm = settings.Idm(23.0, 1.2);
  fit.residual.assign(400, 0.0f);  // with its (zero) residual: drivers: calibrated
  calibration.drivers.push_back(fit);
  const std::unordered_map<int, double> mean_speeds{{1, 25.0}};
  TrafficModel model(road, kDt, settings, 42, &mean_speeds, &calibration, 0);
  const auto recorded = [](int k) {
    return std::vector<AgentSample>{Car(1, 0, 100.0 + 25.0 * kDt * k, 25.0)};
  };
  // The ego 40 m ahead at 20 m/s, off every record (there is no recorded ego).
  EgoSample ego{0.0, 145.0, 0.0, 0.0, 20.0, 0.0, 0.0, 0, 145.0, 0.0, 4.5, 2.0};
  std::vector<AgentSample> agents;
  model.Start(recorded(0), ego_ahead ? &ego : nullptr, &agents);
  TrackingRun run;
  const int steps = 300;  // 12 s
  for (int k = 0; k < steps; ++k) {
    const EgoSample now = ego;
    ego.x += ego.v * kDt;
    ego.p = ego.x;
    ego.t += kDt;
    model.Step(recorded(k + 1), ego_ahead ? &now : nullptr, &agents);
    const AgentSample* car = Find(agents, 1);
    EXPECT_NE(car, nullptr);
    if (car == nullptr) break;
    EXPECT_TRUE(car->reactive);
    if (ego_ahead) run.min_gap = std::min(run.min_gap, ego.x - car->x - 4.5);
    run.final_error = 100.0 + 25.0 * kDt * (k + 1) - car->x;
  }
  return run;
}

// Record tracking (TrafficSettings::record_tracking) holds a driver whose situation is the
// recorded one on its record where its fitted IDM would drift, never beyond what IDM allows
// behind its leader, and not at all once the ego (off its record) has become its leader.
TEST(TrafficModelTest, RecordTrackingHoldsACalibratedDriverOnItsRecordButNotIntoTheEgo) {
  const TrackingRun drift = RunRecordTracking(0.0, false);
  EXPECT_GT(drift.final_error, 10.0);  // the too-slow fit falls behind its record
  const TrackingRun tracked = RunRecordTracking(0.5, false);
  // A proportional pull against the fit's bias (-0.55 m/s^2 at 25 m/s): 2.2 m behind.
  EXPECT_LT(std::abs(tracked.final_error), 3.0);
  // The ego ahead at 20 m/s: the record (25 m/s) would drive into it; the driver follows it.
  const TrackingRun behind_ego = RunRecordTracking(0.5, true);
  EXPECT_GT(behind_ego.min_gap, TrafficSettings{}.d_min);
  EXPECT_GT(behind_ego.final_error, 30.0);
}

TEST(TrafficModelTest, OverlapsCountOnlyWithAModelDrivenVehicle) {
  std::vector<AgentSample> agents{Car(1, 0, 100.0, 20.0), Car(2, 0, 103.0, 20.0),
                                  Car(3, 1, 100.0, 20.0)};
  EXPECT_TRUE(OverlappingTrafficPairs(agents).empty());  // replayed only
  agents[1].reactive = true;
  const auto pairs = OverlappingTrafficPairs(agents);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], std::make_pair(1, 2));
  agents[1].x = 105.0;  // 0.5 m apart
  EXPECT_TRUE(OverlappingTrafficPairs(agents).empty());
}

TEST(TrafficModelTest, SettingsReadStrictlyAndRejectBadValues) {
  const TrafficSettings settings = yaml::LoadYamlString<TrafficSettings>(
      "mode: hybrid\ninteraction_distance_m: 35\npoliteness: {mean: 0.2, sd: 0.1, min: 0, max: "
      "0.5}\n");
  EXPECT_EQ(settings.mode, TrafficMode::kHybrid);
  EXPECT_EQ(settings.interaction_distance, 35.0);
  EXPECT_EQ(settings.politeness.mean, 0.2);
  const TrafficSettings back =
      yaml::LoadYamlString<TrafficSettings>(yaml::SaveYamlString(settings));
  EXPECT_EQ(back.mode, TrafficMode::kHybrid);
  EXPECT_EQ(back.politeness.max, 0.5);
  EXPECT_EQ(back.lane_change_duration.mean, settings.lane_change_duration.mean);
  EXPECT_THROW(yaml::LoadYamlString<TrafficSettings>("mode: chaotic\n"), yaml::YamlError);
  EXPECT_THROW(yaml::LoadYamlString<TrafficSettings>("interaction_distance: 3\n"),
               yaml::YamlError);
  TrafficSettings bad;
  bad.politeness = {0.3, 0.1, 0.5, 1.0};  // mean below min
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("politeness"), std::string::npos) << error;
  EXPECT_EQ(ParseTrafficMode("reactive"), TrafficMode::kReactive);
  EXPECT_EQ(ParseTrafficMode("nope"), std::nullopt);
  EXPECT_STREQ(ToString(TrafficMode::kHybrid), "hybrid");
}

class ScenarioOverrideTest : public ::testing::Test {
 protected:
  std::filesystem::path Write(const std::string& traffic_block) {
    const std::filesystem::path source =
        std::filesystem::path(MERGE_SOURCE_DIR) / "configs" / "scenarios" / "scenario1.yaml";
    std::ifstream in(source);
    std::string text, line;
    while (std::getline(in, line)) {
      if (line.rfind("dataset_dir:", 0) == 0) {
        line = "dataset_dir: " + (source.parent_path() / "../../data/exid_synthetic").string();
      }
      text += line + "\n";
    }
    const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                       ("traffic_override_" + std::to_string(::getpid()) + ".yaml");
    std::ofstream(file) << text << traffic_block;
    files_.push_back(file);
    return file;
  }
  void TearDown() override {
    for (const auto& file : files_) std::filesystem::remove(file);
  }
  std::vector<std::filesystem::path> files_;
};

TEST_F(ScenarioOverrideTest, AppliedOnTopOfTheExperimentsTraffic) {
  const ScenarioSpec spec = LoadScenario(Write("traffic:\n  mode: hybrid\n  d_min_m: 3\n"));
  ASSERT_TRUE(spec.traffic.present());
  TrafficSettings experiment;
  experiment.interaction_distance = 70.0;
  const TrafficSettings effective = ApplyTrafficOverride(experiment, spec.traffic);
  EXPECT_EQ(effective.mode, TrafficMode::kHybrid);
  EXPECT_EQ(effective.d_min, 3.0);
  EXPECT_EQ(effective.interaction_distance, 70.0);  // kept from the experiment
  // Without the block: no override, and the scenario reads as before.
  const ScenarioSpec plain = LoadScenario(Write(""));
  EXPECT_FALSE(plain.traffic.present());
  EXPECT_EQ(plain.name, spec.name);
  EXPECT_EQ(ApplyTrafficOverride(experiment, plain.traffic).mode, TrafficMode::kReplay);
}

TEST_F(ScenarioOverrideTest, ABadOverrideNamesFileLineAndKey) {
  const std::filesystem::path file = Write("traffic:\n  mode: reactive\n  modee: hybrid\n");
  try {
    LoadScenario(file);
    FAIL() << "expected a YamlError";
  } catch (const yaml::YamlError& e) {
    EXPECT_EQ(e.file(), file.string());
    EXPECT_EQ(e.key(), "traffic.modee");
    EXPECT_GT(e.line(), 10);
  }
  EXPECT_THROW(LoadScenario(Write("traffic: {max_decel_mps2: 1}\n")), yaml::YamlError);
}

}  // namespace
}  // namespace merge
