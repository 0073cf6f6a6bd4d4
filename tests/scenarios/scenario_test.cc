#include "scenarios/scenario.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <set>
#include <sstream>

#include "recordings/lanelet2/lanelet2_map.h"

namespace merge {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

/// Recording 3 at location 7: track 0 (car, frames 0..99) and track 1 (car, frames 10..59).
Recording MakeRecording() {
  RecordingMeta meta;
  meta.recording_id = 3;
  meta.location_id = 7;
  meta.frame_rate = 25.0;
  std::vector<TrackMeta> tracks = {{0, 0, 99, 100, 2.0, 4.5, "car"},
                                   {1, 10, 59, 50, 2.0, 4.5, "car"}};
  TrackColumns rows;
  const std::vector<std::int64_t> lanelet = {1001};
  for (const TrackMeta& t : tracks) {
    for (int f = t.initial_frame; f <= t.final_frame; ++f) {
      TrackRow r;
      r.track_id = t.track_id;
      r.frame = f;
      r.track_lifetime = f - t.initial_frame;
      r.x_center = 0.8 * f;
      r.y_center = -3.75 * t.track_id;
      r.width = t.width;
      r.length = t.length;
      r.lanelet_id = lanelet;
      rows.AppendRow(r);
    }
  }
  return Recording(meta, tracks, std::move(rows));
}

class ScenarioTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("merge_scenario_test_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    WriteRecording(MakeRecording(), root_ / "dataset/data", 3);
    map_ = root_ / "dataset/maps/lanelet2/7_synthetic_onramp/location7.osm";
    fs::create_directories(map_.parent_path());
    std::ofstream(map_) << "<osm/>\n";
    fs::create_directories(root_ / "configs");
    yaml_ = root_ / "configs/s.yaml";
  }
  void TearDown() override { fs::remove_all(root_); }

  /// Writes the scenario file: the valid fields, with `replace` substituted for the line that
  /// starts with the same key (or appended), and lines whose key is in `remove` left out.
  void WriteYaml(const std::vector<std::string>& replace = {},
                 const std::vector<std::string>& remove = {}) {
    std::vector<std::string> lines = {"name: unit_merge",
                                      "description: two cars on a straight road",
                                      "dataset_dir: ../dataset",
                                      "recording_id: 3",
                                      "ego_track_id: 1",
                                      "start_frame: 20",
                                      "duration_s: 2.0",
                                      "target_lanelet_id: 1001"};
    auto key_of = [](const std::string& line) { return line.substr(0, line.find(':')); };
    for (const auto& r : replace) {
      bool found = false;
      for (auto& line : lines) {
        if (key_of(line) == key_of(r)) {
          line = r;
          found = true;
        }
      }
      if (!found) lines.push_back(r);
    }
    std::ofstream out(yaml_);
    for (const auto& line : lines) {
      if (std::find(remove.begin(), remove.end(), key_of(line)) == remove.end()) {
        out << line << "\n";
      }
    }
  }

  /// Expects LoadScenario to throw yaml::YamlError containing every part.
  void ExpectError(const std::vector<std::string>& parts) {
    try {
      LoadScenario(yaml_);
      ADD_FAILURE() << "LoadScenario did not throw";
    } catch (const yaml::YamlError& e) {
      for (const auto& part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
    }
  }

  fs::path root_;
  fs::path map_;
  fs::path yaml_;
};

TEST_F(ScenarioTest, LoadsAndResolvesRelativeToTheYamlFolder) {
  WriteYaml();
  const ScenarioSpec s = LoadScenario(yaml_);
  EXPECT_EQ(s.name, "unit_merge");
  EXPECT_EQ(s.description, "two cars on a straight road");
  EXPECT_EQ(s.recording_id, 3);
  EXPECT_EQ(s.ego_track_id, 1);
  EXPECT_EQ(s.start_frame, 20);
  EXPECT_EQ(s.duration_s, 2.0);
  EXPECT_EQ(s.target_lanelet_id, 1001);
  EXPECT_EQ(s.source_file, yaml_);
  const fs::path dataset = fs::absolute(root_ / "dataset").lexically_normal();
  EXPECT_EQ(s.dataset_dir, dataset);
  EXPECT_EQ(s.dataset.files.tracks, dataset / "data/03_tracks.csv");
  EXPECT_EQ(s.dataset.files.tracks_meta, dataset / "data/03_tracksMeta.csv");
  EXPECT_EQ(s.dataset.files.recording_meta, dataset / "data/03_recordingMeta.csv");
  EXPECT_EQ(s.dataset.map, dataset / "maps/lanelet2/7_synthetic_onramp/location7.osm");
  EXPECT_EQ(s.dataset.meta.location_id, 7);
  EXPECT_EQ(s.ego.track_id, 1);
  EXPECT_EQ(s.ego.initial_frame, 10);
  EXPECT_EQ(s.end_frame, 70);
  EXPECT_DOUBLE_EQ(s.frame_period(), 0.04);
  // The resolved scenario reads its recording.
  EXPECT_EQ(ReadRecording(s.dataset.files).TrackIdsAtFrame(s.start_frame),
            (std::vector<int>{0, 1}));
}

TEST_F(ScenarioTest, AbsoluteDatasetDirAndNoDescription) {
  WriteYaml({"dataset_dir: " + (root_ / "dataset").string()}, {"description"});
  const ScenarioSpec s = LoadScenario(yaml_);
  EXPECT_EQ(s.description, "");
  EXPECT_EQ(s.dataset.map, fs::absolute(map_).lexically_normal());
}

TEST_F(ScenarioTest, SavedSpecReadsBack) {
  WriteYaml();
  const ScenarioSpec s = LoadScenario(yaml_);
  const std::string text = yaml::SaveYamlString(s);
  const ScenarioSpec back = yaml::LoadYamlString<ScenarioSpec>(text);
  EXPECT_EQ(back.name, s.name);
  EXPECT_EQ(back.dataset_dir, s.dataset_dir);
  EXPECT_EQ(back.duration_s, s.duration_s);
  EXPECT_EQ(back.target_lanelet_id, s.target_lanelet_id);
}

TEST_F(ScenarioTest, LabelsAreReadInOrderAsTextAndLeaveTheRestUnchanged) {
  WriteYaml({"labels: {location: L03_curve_left, regime: dense, tier: hard, split: dev, "
             "density_veh_per_km: 41.2, quoted: '007', flag: true}"});
  const ScenarioSpec s = LoadScenario(yaml_);
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"location", "L03_curve_left"}, {"regime", "dense"},  {"tier", "hard"},  {"split", "dev"},
      {"density_veh_per_km", "41.2"},  {"quoted", "007"}, {"flag", "true"}};
  EXPECT_EQ(s.labels, expected);
  EXPECT_EQ(s.Label("tier"), "hard");
  EXPECT_EQ(s.Label("density_veh_per_km"), "41.2");
  EXPECT_EQ(s.Label("no_such_label"), "");
  EXPECT_EQ(s.locations.Line("labels.regime"), 9);
  // The other keys read as without labels, and the saved spec has no labels key.
  WriteYaml();
  const ScenarioSpec plain = LoadScenario(yaml_);
  EXPECT_TRUE(plain.labels.empty());
  EXPECT_EQ(plain.Label("tier"), "");
  EXPECT_EQ(s.name, plain.name);
  EXPECT_EQ(s.end_frame, plain.end_frame);
  EXPECT_EQ(yaml::SaveYamlString(s), yaml::SaveYamlString(plain));
  // A block mapping, beside a traffic override.
  WriteYaml({"traffic: {mode: hybrid}", "labels:", "  tier: easy", "  regime: sparse"});
  const ScenarioSpec block = LoadScenario(yaml_);
  EXPECT_EQ(block.labels, (std::vector<std::pair<std::string, std::string>>{
                              {"tier", "easy"}, {"regime", "sparse"}}));
  EXPECT_TRUE(block.traffic.present());
}

TEST_F(ScenarioTest, BadLabelsNameFileLineAndKey) {
  WriteYaml({"labels: hard"});
  ExpectError({yaml_.string() + ":9: key 'labels': expected a mapping of label names to values, "
                                "got 'hard'"});
  WriteYaml({"labels: [easy, hard]"});
  ExpectError({yaml_.string() + ":9: key 'labels': expected a mapping of label names to values"});
  WriteYaml({"labels:"});
  ExpectError({yaml_.string() + ":9: key 'labels': expected a mapping", "got null"});
  WriteYaml({"labels:", "  tier: hard", "  regime: [dense, merge]"});
  ExpectError({yaml_.string() + ":11: key 'labels.regime': expected a scalar (text or a number), "
                                "got a sequence"});
  WriteYaml({"labels:", "  location: {id: 3}"});
  ExpectError({yaml_.string() + ":10: key 'labels.location': expected a scalar (text or a "
                                "number), got a mapping"});
  WriteYaml({"labels: {tier: ~}"});
  ExpectError({yaml_.string() + ":9: key 'labels.tier': expected a scalar", "got null"});
  WriteYaml({"labels: {tier: hard,", "  regime: dense, tier: easy}"});
  ExpectError({yaml_.string() + ":10: key 'labels.tier': expected each label once, got a "
                                "repeated label"});
  // The same text through ParseScenario names the stand-in file.
  try {
    ParseScenario("name: x\nlabels: 3\n", root_ / "configs/in_memory.yaml");
    ADD_FAILURE() << "ParseScenario did not throw";
  } catch (const yaml::YamlError& e) {
    EXPECT_EQ(e.file(), (root_ / "configs/in_memory.yaml").string());
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.key(), "labels");
  }
}

TEST_F(ScenarioTest, MissingFileUnknownKeyAndBadValues) {
  ExpectError({yaml_.string() + ": cannot open the file"});

  WriteYaml({"ego_track: 1"});
  ExpectError({yaml_.string() + ":9: key 'ego_track': expected one of the keys name, "
                                "description, dataset_dir, recording_id, ego_track_id, "
                                "start_frame, duration_s, target_lanelet_id, got an unknown key"});

  WriteYaml({"duration_s: -1"});
  ExpectError({yaml_.string() + ":7: key 'duration_s': expected a number > 0, got '-1'"});

  WriteYaml({"start_frame: -5"});
  ExpectError({yaml_.string() + ":6: key 'start_frame': expected a number >= 0, got '-5'"});

  WriteYaml({"recording_id: three"});
  ExpectError({yaml_.string() + ":4: key 'recording_id': expected an integer, got 'three'"});

  WriteYaml({}, {"ego_track_id"});
  ExpectError({yaml_.string() + ":1: key 'ego_track_id': expected a value (the key is "
                                "required), got no such key"});

  WriteYaml({"name: ''"});
  ExpectError({":1: key 'name': expected a non-empty value"});
}

TEST_F(ScenarioTest, DatasetProblemsNameTheKeyAndTheMissingFile) {
  WriteYaml({"dataset_dir: ../nowhere"});
  ExpectError({yaml_.string() + ":3: key 'dataset_dir': expected a dataset folder holding "
                                "data/ and maps/, got '../nowhere' (no folder",
               "nowhere/data)"});

  WriteYaml({"recording_id: 4"});
  ExpectError({yaml_.string() + ":4: key 'recording_id': expected a recording of the dataset "
                                "at",
               "got 4 (missing file", "04_recordingMeta.csv)"});

  WriteYaml();
  fs::remove(map_);
  ExpectError({yaml_.string() + ":3: key 'dataset_dir': expected a dataset folder with the "
                                "recording's files and lanelet2 map, got '../dataset'",
               "no lanelet2 map for location 7"});
}

TEST_F(ScenarioTest, EgoTrackAndFramesAreChecked) {
  WriteYaml({"ego_track_id: 5"});
  ExpectError({yaml_.string() + ":5: key 'ego_track_id': expected a track of recording 3 "
                                "(2 tracks in",
               "got 5"});

  WriteYaml({"start_frame: 60"});
  ExpectError({yaml_.string() + ":6: key 'start_frame': expected a frame in [10, 59], where "
                                "ego track 1 exists, got 60"});

  WriteYaml({"duration_s: 4"});
  ExpectError({yaml_.string() + ":7: key 'duration_s': expected at most 3.16 s (the "
                                "recording's last frame is 99, start_frame 20, 25 Hz), got 4"});

  WriteYaml({"duration_s: 3.16"});
  EXPECT_EQ(LoadScenario(yaml_).end_frame, 99);
}

// ---- The scenarios merge-bench ships ----------------------------------------------------------

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ShippedScenariosTest, LoadAndMatchTheirRecordingsAndMap) {
  const fs::path configs = fs::path(MERGE_SOURCE_DIR) / "configs/scenarios";
  const fs::path out = fs::temp_directory_path() /
                       ("merge_shipped_scenarios_" + std::to_string(::getpid()));
  int loaded = 0;
  for (int i = 1; i <= 3; ++i) {
    const fs::path yaml = configs / ("scenario" + std::to_string(i) + ".yaml");
    SCOPED_TRACE(yaml.string());
    const ScenarioSpec s = LoadScenario(yaml);
    const Recording recording = ReadRecording(s.dataset.files);  // validates against tracksMeta
    ASSERT_TRUE(recording.StateAt(s.ego_track_id, s.start_frame).has_value());
    EXPECT_LE(s.end_frame, recording.last_frame());

    // Every lanelet named in tracks.csv, and the target lanelet, exist in the map.
    const Lanelet2Map map = LoadLanelet2Map(
        s.dataset.map.string(), UtmOrigin{recording.meta().x_utm_origin,
                                          recording.meta().y_utm_origin});
    EXPECT_TRUE(map.lanelets.count(s.target_lanelet_id)) << s.target_lanelet_id;
    const std::set<std::int64_t> used(recording.rows().lanelet_id.values.begin(),
                                      recording.rows().lanelet_id.values.end());
    for (std::int64_t id : used) EXPECT_TRUE(map.lanelets.count(id)) << "lanelet " << id;

    // The shipped files are exactly what the writer produces from what the reader reads.
    WriteRecording(recording, out, s.recording_id);
    const RecordingFiles again = RecordingFilesIn(out, s.recording_id);
    EXPECT_EQ(ReadText(again.recording_meta), ReadText(s.dataset.files.recording_meta));
    EXPECT_EQ(ReadText(again.tracks_meta), ReadText(s.dataset.files.tracks_meta));
    EXPECT_TRUE(ReadText(again.tracks) == ReadText(s.dataset.files.tracks))
        << s.dataset.files.tracks.string() << " is not byte-identical after read and write";
    ++loaded;
  }
  fs::remove_all(out);
  EXPECT_EQ(loaded, 3);
}

}  // namespace
}  // namespace merge
