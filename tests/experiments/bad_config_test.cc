// The experiment configs of the bad-input corpus (tests/bad_inputs/expected.yaml, section
// experiments): each fails with one error of its type that names the file, where and what; those
// found only when the runner loads a scenario's recording and map fail before anything is
// written. End to end, run_experiment on every case with --out pointing at the results of an
// earlier good run exits non-zero with that one error on stderr and leaves every file of the
// folder byte-identical (and adds none).
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "planners/registry.h"
#include "recordings/exid/exid_recording.h"
#include "recordings/lanelet2/lanelet2_map.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

namespace fs = std::filesystem;
using testing::ReadText;
using testing::TempDir;
using testing::ToolsDir;

const fs::path kCorpus = fs::path(MERGE_SOURCE_DIR) / "tests" / "bad_inputs";

struct Case {
  std::string file;
  std::vector<std::string> error;
  std::string names;
  // "" (LoadExperimentConfig fails), "run" (RunExperiment fails) or "maps" (RunExperiment fails,
  // and run_experiment finds it up front with CheckScenarioMaps, before --resume's check).
  std::string stage;
  std::string type;
  bool missing = false;
};

YAML::Node Section() {
  return YAML::LoadFile((kCorpus / "expected.yaml").string())["experiments"];
}

std::vector<Case> Cases() {
  std::vector<Case> cases;
  for (const YAML::Node& node : Section()["cases"]) {
    Case c;
    c.file = node["file"].as<std::string>();
    c.error = node["error"].as<std::vector<std::string>>();
    c.names = node["names"] ? node["names"].as<std::string>() : c.file;
    c.stage = node["stage"] ? node["stage"].as<std::string>() : "";
    c.type = node["type"].as<std::string>();
    c.missing = node["missing"] && node["missing"].as<bool>();
    cases.push_back(std::move(c));
  }
  return cases;
}

void CheckMessage(const Case& c, const std::string& message) {
  EXPECT_EQ(message.find('\n'), std::string::npos) << c.file << ": not one line: " << message;
  EXPECT_NE(message.find(fs::path(c.names).filename().string()), std::string::npos)
      << c.file << ": the message does not name " << c.names << ": " << message;
  for (const std::string& part : c.error) {
    EXPECT_NE(message.find(part), std::string::npos)
        << c.file << ": expected '" << part << "' in: " << message;
  }
}

// Whether `error` is exactly of the case's type (the readers' types derive from runtime_error).
bool HasType(const Case& c, const std::exception& error) {
  const bool yaml = dynamic_cast<const yaml::YamlError*>(&error) != nullptr;
  const bool map = dynamic_cast<const MapError*>(&error) != nullptr;
  const bool recording = dynamic_cast<const RecordingFormatError*>(&error) != nullptr;
  if (c.type == "YamlError") return yaml;
  if (c.type == "MapError") return map;
  if (c.type == "RecordingFormatError") return recording;
  if (c.type == "runtime_error") {
    return !yaml && !map && !recording && dynamic_cast<const std::runtime_error*>(&error);
  }
  ADD_FAILURE() << c.file << ": unknown error type '" << c.type << "'";
  return false;
}

TEST(BadConfigTest, EveryBadConfigIsOneClearErrorBeforeAnythingIsWritten) {
  const std::vector<Case> cases = Cases();
  ASSERT_GE(cases.size(), 20u);
  const fs::path dir = TempDir("bad_config");
  for (const Case& c : cases) {
    EXPECT_EQ(fs::exists(kCorpus / c.file), !c.missing) << c.file;
    ASSERT_TRUE(c.stage.empty() || c.stage == "run" || c.stage == "maps")
        << c.file << ": stage " << c.stage;
    const fs::path out = dir / fs::path(c.file).stem();
    try {
      const ExperimentConfig config = LoadExperimentConfig(kCorpus / c.file);
      if (c.stage.empty()) {
        ADD_FAILURE() << c.file << ": accepted";
        continue;
      }
      RunnerOptions options;
      options.progress = false;
      options.out_dir = out;
      RunExperiment(config, options);
      ADD_FAILURE() << c.file << ": ran";
    } catch (const std::exception& error) {
      EXPECT_TRUE(HasType(c, error)) << c.file << ": not a " << c.type << ": " << error.what();
      if (!c.stage.empty()) {
        EXPECT_FALSE(fs::exists(out)) << c.file << ": the runner wrote " << out << " first";
      }
      CheckMessage(c, error.what());
    }
  }
}

TEST(BadConfigTest, EveryCorpusConfigIsIndexed) {
  std::set<std::string> indexed;
  for (const Case& c : Cases()) EXPECT_TRUE(indexed.insert(c.file).second) << c.file;
  for (const auto& file : Section()["valid"].as<std::vector<std::string>>()) indexed.insert(file);
  for (const auto& entry : fs::directory_iterator(kCorpus / "experiments")) {
    const std::string file = "experiments/" + entry.path().filename().string();
    EXPECT_TRUE(indexed.count(file)) << file << " is not in expected.yaml";
  }
}

// Every planner type with parameters of its own has a case whose params its IsValid rejects
// (ReadPlannerParams reports it at the params' file and line): a new planner gets one too.
TEST(BadConfigTest, EveryPlannerTypeHasAnInvalidParamsCase) {
  std::set<std::string> files;
  for (const Case& c : Cases()) files.insert(c.file);
  for (const PlannerRegistration& registration : RegisteredPlanners()) {
    if (registration.type == "python") continue;  // its params are a module and a class
    EXPECT_TRUE(files.count("experiments/invalid_params_" + registration.type + ".yaml"))
        << registration.type << " has no tests/bad_inputs/experiments/invalid_params_"
        << registration.type << ".yaml";
  }
}

// ---- run_experiment end to end ------------------------------------------------------------------

// Every file under `dir` (relative path -> bytes).
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) {
      files[fs::relative(entry.path(), dir).string()] = ReadText(entry.path());
    } else if (entry.is_directory()) {
      files[fs::relative(entry.path(), dir).string() + "/"] = "";
    }
  }
  return files;
}

struct Invocation {
  int status = -1;
  std::string out;
  std::string err;
};

Invocation RunExperimentBinary(const std::string& arguments, const fs::path& logs) {
  const fs::path out = logs / "stdout.txt";
  const fs::path err = logs / "stderr.txt";
  const std::string command = "'" + (ToolsDir() / "run_experiment").string() + "' " + arguments +
                              " > '" + out.string() + "' 2> '" + err.string() + "'";
  const int status = std::system(command.c_str());
  Invocation result;
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = ReadText(out);
  result.err = ReadText(err);
  return result;
}

TEST(BadConfigTest, RunExperimentRejectsEveryBadInputAndKeepsEarlierResults) {
  const fs::path dir = TempDir("bad_config_e2e");
  const fs::path results = dir / "results";
  const fs::path logs = dir / "logs";
  fs::create_directories(logs);
  const fs::path good = kCorpus / Section()["valid"][0].as<std::string>();
  const Invocation first = RunExperimentBinary(
      "'" + good.string() + "' --quiet --jobs 1 --out '" + results.string() + "'", logs);
  ASSERT_EQ(first.status, 0) << first.out << first.err;
  const std::map<std::string, std::string> before = Snapshot(results);
  ASSERT_TRUE(before.count("runs.csv") && before.count("manifest.yaml") &&
              before.count("summary.md"))
      << "the good run did not write its results";
  ASSERT_GE(ReadRunsCsv(results / "runs.csv").rows.size(), 2u);

  for (const Case& c : Cases()) {
    for (const std::string extra : {"", " --resume"}) {
      SCOPED_TRACE(c.file + extra);
      const Invocation run = RunExperimentBinary(
          "'" + (kCorpus / c.file).string() + "' --quiet --out '" + results.string() + "'" + extra,
          logs);
      EXPECT_NE(run.status, 0) << run.out << run.err;
      EXPECT_EQ(run.out, "") << "stdout";
      // One line: "run_experiment: [CONFIG: ]MESSAGE".
      ASSERT_FALSE(run.err.empty());
      EXPECT_EQ(run.err.back(), '\n');
      const std::string line = run.err.substr(0, run.err.size() - 1);
      EXPECT_EQ(line.rfind("run_experiment: ", 0), 0u) << line;
      if (c.stage == "run" && !extra.empty()) {
        // The config loads but its hash (of the scenario files) differs from the earlier run's:
        // --resume refuses the folder before it loads the bad recording or map.
        Case resume = c;
        resume.names = "runs.csv";
        resume.error = {"runs.csv: row 2 was written for config hash", "resume into a new --out"};
        CheckMessage(resume, line);
      } else {
        CheckMessage(c, line);
      }
      const std::map<std::string, std::string> after = Snapshot(results);
      EXPECT_TRUE(after == before) << "the results folder changed";
      for (const auto& [file, text] : after) {
        const auto it = before.find(file);
        EXPECT_TRUE(it != before.end()) << "new file " << file;
        if (it != before.end()) {
          EXPECT_TRUE(it->second == text) << "changed file " << file;
        }
      }
    }
  }
}

// A researcher's dataset edited after a good run (same config, so --resume accepts the folder):
// the bad file is found when the runner loads the scenario, or when the config loads it, before
// anything is written, with or without --resume.
TEST(BadConfigTest, DatasetBrokenAfterAGoodRunKeepsTheResults) {
  const fs::path dir = TempDir("bad_config_edited");
  const fs::path dataset = dir / "dataset";
  fs::copy(kCorpus / "datasets" / "small", dataset, fs::copy_options::recursive);
  std::ofstream(dir / "scenario.yaml")
      << "name: edited\ndataset_dir: dataset\nrecording_id: 1\nego_track_id: 0\nstart_frame: 0\n"
         "duration_s: 0.12\ntarget_lanelet_id: 11\n";
  std::ofstream(dir / "config.yaml")
      << "name: edited\nruns: 2\nscenarios: [scenario.yaml]\nplanners:\n"
         "  - {name: human, type: human}\n  - {name: idm_mobil, type: idm_mobil}\n";
  const fs::path results = dir / "results";
  const fs::path logs = dir / "logs";
  fs::create_directories(logs);
  const std::string arguments =
      "'" + (dir / "config.yaml").string() + "' --quiet --jobs 1 --out '" + results.string() + "'";
  const Invocation first = RunExperimentBinary(arguments, logs);
  ASSERT_EQ(first.status, 0) << first.out << first.err;
  const std::map<std::string, std::string> before = Snapshot(results);
  ASSERT_EQ(ReadRunsCsv(results / "runs.csv").rows.size(), 4u);

  struct Edit {
    fs::path target;                 // in the dataset
    std::string replacement;         // corpus file
    std::vector<std::string> error;  // besides the target's name
  };
  const fs::path data = dataset / "data";
  const fs::path map = dataset / "maps" / "lanelet2" / "1_small" / "location1.osm";
  const std::vector<Edit> edits = {
      {map, "maps/no_lanes.osm", {"location1.osm: empty map: no lanelets"}},
      {map, "maps/lanelet_missing_way.osm", {"location1.osm:52:", "references missing way 7"}},
      {data / "01_tracks.csv",
       "exid/tracks_nan_x.csv",
       {"01_tracks.csv:4:", "'xCenter'", "finite"}},
      {data / "01_tracks.csv",
       "exid/tracks_frames_out_of_order.csv",
       {"01_tracks.csv:4:", "out of order"}},
      {data / "01_tracksMeta.csv",
       "exid/tm_negative_width.csv",
       {"01_tracksMeta.csv:3:", "'width'", "> 0"}},
      {data / "01_recordingMeta.csv",
       "exid/rm_inf_utm_origin.csv",
       {"01_recordingMeta.csv:2:", "'xUtmOrigin'"}},
  };
  for (const Edit& edit : edits) {
    const std::string original = ReadText(edit.target);
    fs::copy_file(kCorpus / edit.replacement, edit.target, fs::copy_options::overwrite_existing);
    for (const std::string extra : {"", " --resume"}) {
      SCOPED_TRACE(edit.replacement + extra);
      const Invocation run = RunExperimentBinary(arguments + extra, logs);
      EXPECT_NE(run.status, 0) << run.out << run.err;
      EXPECT_EQ(run.out, "");
      ASSERT_FALSE(run.err.empty());
      EXPECT_EQ(run.err.find('\n'), run.err.size() - 1) << run.err;
      Case c{edit.replacement, edit.error, edit.target.string(), "run", "", false};
      CheckMessage(c, run.err.substr(0, run.err.size() - 1));
      EXPECT_TRUE(Snapshot(results) == before) << "the results folder changed";
    }
    std::ofstream(edit.target, std::ios::binary) << original;
  }
  // Repaired, --resume finds every run done and rewrites the same rows.
  const Invocation again = RunExperimentBinary(arguments + " --resume", logs);
  EXPECT_EQ(again.status, 0) << again.out << again.err;
}

}  // namespace
}  // namespace merge

namespace merge {
namespace {

// Several configs in one invocation: a bad map in the second is found before the first runs.
TEST(BadConfigTest, ABadMapInALaterConfigStopsBeforeTheFirstRun) {
  const fs::path dir = TempDir("bad_config_later_map");
  const fs::path logs = dir / "logs";
  fs::create_directories(logs);
  const fs::path good = kCorpus / Section()["valid"][0].as<std::string>();
  const fs::path bad = kCorpus / "experiments" / "bad_map_scenario.yaml";
  const Invocation run = RunExperimentBinary(
      fmt::format("'{}' '{}' --quiet --jobs 1 --out '{}'", good.string(), bad.string(),
                  (dir / "results").string()),
      logs);
  EXPECT_NE(run.status, 0);
  EXPECT_NE(run.err.find("empty map: no lanelets"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(dir / "results")) << "the first config ran before the check";
}

}  // namespace
}  // namespace merge
