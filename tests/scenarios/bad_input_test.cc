// The bad-input corpus (tests/bad_inputs/, indexed by tests/bad_inputs/expected.yaml) through the
// lanelet2 map reader and road builder, the three exiD CSV readers and the scenario loader: every
// case fails with one error (a single line) of the reader's type that names the file and contains
// each expected substring (where in the file and what was expected); the valid files the cases
// depart from load and replay; every corpus file of these readers is indexed.
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "recordings/exid/exid_recording.h"
#include "recordings/lanelet2/lanelet2_map.h"
#include "recordings/lanelet2/road_builder.h"
#include "scenarios/scenario.h"
#include "simulation/simulator.h"

namespace merge {
namespace {

namespace fs = std::filesystem;

const fs::path kCorpus = fs::path(MERGE_SOURCE_DIR) / "tests" / "bad_inputs";
// The UTM origin of the corpus' small dataset (datasets/small/data/01_recordingMeta.csv).
constexpr double kOriginX = 300000.0;
constexpr double kOriginY = 5630000.0;

struct Case {
  std::string file;                 // relative to kCorpus
  std::vector<std::string> error;   // substrings of the message
  std::string names;                // the file the message must name (default: file)
  std::string stage;                // scenarios: "" (LoadScenario) or "load" (+ LoadedScenario)
  std::string type;                 // scenarios: the error type
  bool missing = false;             // the file must not exist
};

YAML::Node Index() { return YAML::LoadFile((kCorpus / "expected.yaml").string()); }

std::vector<Case> Cases(const std::string& section) {
  std::vector<Case> cases;
  for (const YAML::Node& node : Index()[section]["cases"]) {
    Case c;
    c.file = node["file"].as<std::string>();
    c.error = node["error"].as<std::vector<std::string>>();
    c.names = node["names"] ? node["names"].as<std::string>() : c.file;
    c.stage = node["stage"] ? node["stage"].as<std::string>() : "";
    c.type = node["type"] ? node["type"].as<std::string>() : "";
    c.missing = node["missing"] && node["missing"].as<bool>();
    cases.push_back(std::move(c));
  }
  return cases;
}

std::vector<std::string> Valid(const std::string& section) {
  return Index()[section]["valid"].as<std::vector<std::string>>();
}

// The message of the one error `load` throws, which must be an `Error`; "" (and a test failure)
// otherwise.
template <typename Error, typename Load>
std::string ErrorOf(const Case& c, Load&& load) {
  try {
    load();
  } catch (const Error& error) {
    return error.what();
  } catch (const std::exception& error) {
    ADD_FAILURE() << c.file << ": wrong error type: " << error.what();
    return "";
  }
  ADD_FAILURE() << c.file << ": accepted";
  return "";
}

void CheckMessage(const Case& c, const std::string& message) {
  if (message.empty()) return;  // already reported
  EXPECT_EQ(message.find('\n'), std::string::npos) << c.file << ": not one line: " << message;
  EXPECT_NE(message.find(fs::path(c.names).filename().string()), std::string::npos)
      << c.file << ": the message does not name " << c.names << ": " << message;
  for (const std::string& part : c.error) {
    EXPECT_NE(message.find(part), std::string::npos)
        << c.file << ": expected '" << part << "' in: " << message;
  }
}

void CheckExistence(const Case& c) {
  EXPECT_EQ(fs::exists(kCorpus / c.file), !c.missing)
      << c.file << (c.missing ? " must not exist" : " is missing from the corpus");
}

// ---- Maps ---------------------------------------------------------------------------------------

TEST(BadInputTest, ValidMapLoads) {
  for (const std::string& file : Valid("maps")) {
    const LoadedRoad loaded = LoadRoad((kCorpus / file).string(), kOriginX, kOriginY);
    EXPECT_EQ(loaded.road.num_lanes(), 2) << file;
  }
}

TEST(BadInputTest, EveryBadMapIsOneClearError) {
  const std::vector<Case> cases = Cases("maps");
  ASSERT_GE(cases.size(), 15u);
  for (const Case& c : cases) {
    CheckExistence(c);
    CheckMessage(c, ErrorOf<MapError>(c, [&] {
                   LoadRoad((kCorpus / c.file).string(), kOriginX, kOriginY);
                 }));
  }
}

// ---- Recordings ---------------------------------------------------------------------------------

RecordingFiles SmallRecording() {
  return RecordingFilesIn(kCorpus / Valid("recordings").front(), 1);
}

TEST(BadInputTest, ValidRecordingLoads) {
  const Recording recording = ReadRecording(SmallRecording());
  EXPECT_EQ(recording.tracks().size(), 2u);
  EXPECT_EQ(recording.num_rows(), 8u);
}

TEST(BadInputTest, EveryBadRecordingFileIsOneClearError) {
  const std::vector<Case> cases = Cases("recordings");
  ASSERT_GE(cases.size(), 30u);
  for (const Case& c : cases) {
    CheckExistence(c);
    RecordingFiles files = SmallRecording();
    const std::string name = fs::path(c.file).filename().string();
    if (name.rfind("rm_", 0) == 0) {
      files.recording_meta = kCorpus / c.file;
    } else if (name.rfind("tm_", 0) == 0) {
      files.tracks_meta = kCorpus / c.file;
    } else if (name.rfind("tracks_", 0) == 0) {
      files.tracks = kCorpus / c.file;
    } else {
      ADD_FAILURE() << c.file << ": the name must start with rm_, tm_ or tracks_";
      continue;
    }
    CheckMessage(c, ErrorOf<RecordingFormatError>(c, [&] { ReadRecording(files); }));
  }
}

// ---- Scenarios ----------------------------------------------------------------------------------

TEST(BadInputTest, ValidScenarioLoadsAndReplays) {
  for (const std::string& file : Valid("scenarios")) {
    const auto scenario = LoadedScenario::Load(LoadScenario(kCorpus / file));
    SimulationSettings settings;
    settings.replay_recorded_ego = true;
    const SimulationTrace trace = RunClosedLoop(*scenario, settings, Controller(), 1);
    EXPECT_EQ(trace.termination, TerminationReason::kDuration) << file;
    EXPECT_EQ(trace.ego.size(), 4u) << file;
  }
}

TEST(BadInputTest, EveryBadScenarioIsOneClearError) {
  const std::vector<Case> cases = Cases("scenarios");
  ASSERT_GE(cases.size(), 20u);
  for (const Case& c : cases) {
    CheckExistence(c);
    const fs::path file = kCorpus / c.file;
    auto load = [&] {
      const ScenarioSpec spec = LoadScenario(file);
      if (c.stage == "load") LoadedScenario::Load(spec);
    };
    ASSERT_TRUE(c.stage.empty() || c.stage == "load") << c.file << ": stage " << c.stage;
    std::string message;
    if (c.type == "YamlError") {
      message = ErrorOf<yaml::YamlError>(c, load);
    } else if (c.type == "RecordingFormatError") {
      message = ErrorOf<RecordingFormatError>(c, load);
    } else if (c.type == "MapError") {
      message = ErrorOf<MapError>(c, load);
    } else if (c.type == "runtime_error") {
      // The simulator's own checks throw std::runtime_error itself, not one of the readers'.
      try {
        load();
        ADD_FAILURE() << c.file << ": accepted";
      } catch (const yaml::YamlError& error) {
        ADD_FAILURE() << c.file << ": a YamlError: " << error.what();
      } catch (const MapError& error) {
        ADD_FAILURE() << c.file << ": a MapError: " << error.what();
      } catch (const RecordingFormatError& error) {
        ADD_FAILURE() << c.file << ": a RecordingFormatError: " << error.what();
      } catch (const std::runtime_error& error) {
        message = error.what();
      }
    } else {
      ADD_FAILURE() << c.file << ": unknown error type '" << c.type << "'";
      continue;
    }
    CheckMessage(c, message);
  }
}

// ---- The index covers the corpus ----------------------------------------------------------------

TEST(BadInputTest, EveryCorpusFileIsIndexed) {
  std::set<std::string> indexed;
  for (const std::string section : {"maps", "recordings", "scenarios"}) {
    for (const Case& c : Cases(section)) {
      EXPECT_TRUE(indexed.insert(c.file).second) << c.file << " is listed twice";
    }
    for (const std::string& file : Valid(section)) indexed.insert(file);
  }
  for (const std::string folder : {"maps", "exid", "scenarios"}) {
    for (const auto& entry : fs::directory_iterator(kCorpus / folder)) {
      const std::string file = folder + "/" + entry.path().filename().string();
      EXPECT_TRUE(indexed.count(file)) << file << " is not in expected.yaml";
    }
  }
}

}  // namespace
}  // namespace merge
