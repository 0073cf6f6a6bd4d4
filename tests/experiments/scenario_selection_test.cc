// An experiment config's `scenarios` entries beyond plain paths: a glob, and a scenario index
// with a filter (`{index: ..., where: ..., limit: ...}`). Each selects exactly the expected
// scenario files, in the documented order, on a small index over the shipped synthetic dataset;
// the manifest lists the effective files and how they were selected; plain paths write what they
// always wrote; every error names the config file, the line and the key.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

namespace fs = std::filesystem;
using testing::kSource;
using testing::TempDir;
using testing::WriteConfig;

using Names = std::vector<std::string>;

struct Shipped {
  int recording, ego, start_frame, target;
};
// The shipped scenarios' recordings (configs/scenarios/scenario{1,2,3}.yaml).
const Shipped kScenario1{93, 7, 426, 1015};
const Shipped kScenario2{94, 18, 425, 1021};
const Shipped kScenario3{95, 11, 427, 1018};

void WriteScenario(const fs::path& file, const std::string& name, const Shipped& s) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << "name: " << name << "\ndataset_dir: \""
                      << (kSource / "data" / "exid_synthetic").string()
                      << "\"\nrecording_id: " << s.recording << "\nego_track_id: " << s.ego
                      << "\nstart_frame: " << s.start_frame
                      << "\nduration_s: 2\ntarget_lanelet_id: " << s.target << "\n";
}

// DIR/exid/index.csv over DIR/exid/scenarios/*.yaml, columns in an order of their own and one
// the miner does not write (tier); r01_t2 has no front gap.
fs::path MakeDataset(const std::string& name) {
  const fs::path dir = TempDir("selection_" + name);
  WriteScenario(dir / "exid/scenarios/r01_t1.yaml", "r01_t1", kScenario1);
  WriteScenario(dir / "exid/scenarios/r01_t2.yaml", "r01_t2", kScenario2);
  WriteScenario(dir / "exid/scenarios/r02_t3.yaml", "r02_t3", kScenario3);
  WriteScenario(dir / "exid/scenarios/r02_t4.yaml", "r02_t4", kScenario1);
  std::ofstream(dir / "exid/index.csv")
      << "scenario,file,location,tier,density_veh_per_km,front_gap_m,truck_bounds_gap\n"
         "r01_t1,scenarios/r01_t1.yaml,1,easy,25,40,false\n"
         "r01_t2,scenarios/r01_t2.yaml,1,hard,12,,true\n"
         "r02_t3,scenarios/r02_t3.yaml,2,hard,30,8,false\n"
         "r02_t4,scenarios/r02_t4.yaml,2,medium,5,15,false\n";
  return dir;
}

// A config whose scenarios are `entries` (YAML lines of a block sequence, each "  - ...").
std::string Config(const std::string& entries) {
  return "name: selection\nruns: 1\nwrite_traces: false\nscenarios:\n" + entries +
         "planners:\n  - {name: human, type: human}\n";
}

Names ScenarioNames(const ExperimentConfig& config) {
  Names names;
  for (const ScenarioSpec& s : config.scenarios) names.push_back(s.name);
  return names;
}

Names Select(const fs::path& dir, const std::string& entries) {
  return ScenarioNames(LoadExperimentConfig(WriteConfig(dir, Config(entries))));
}

TEST(ScenarioSelectionTest, IndexWithFilterSelectsExactlyTheMatchingRows) {
  const fs::path dir = MakeDataset("index");
  EXPECT_EQ(Select(dir, "  - {index: exid/index.csv}\n"),
            (Names{"r01_t1", "r01_t2", "r02_t3", "r02_t4"}));
  EXPECT_EQ(
      Select(dir,
             "  - {index: exid/index.csv, where: location == 2 and density_veh_per_km > 20}\n"),
      (Names{"r02_t3"}));
  EXPECT_EQ(
      Select(
          dir,
          "  - index: exid/index.csv\n"
          "    where: (tier == \"hard\" or front_gap_m < 20) and not truck_bounds_gap == true\n"),
      (Names{"r02_t3", "r02_t4"}));
  EXPECT_EQ(Select(dir, "  - {index: exid/index.csv, where: \"front_gap_m == ''\"}\n"),
            (Names{"r01_t2"}));
  EXPECT_EQ(Select(dir, "  - {index: exid/index.csv, where: front_gap_m > 10, limit: 1}\n"),
            (Names{"r01_t1"}));
  EXPECT_EQ(Select(dir, "  - {index: exid/index.csv, limit: 9}\n").size(), 4u);

  const ExperimentConfig config = LoadExperimentConfig(
      WriteConfig(dir, Config("  - {index: exid/index.csv, where: tier != 'hard', limit: 5}\n")));
  ASSERT_EQ(config.scenario_files.size(), 2u);
  // The index's `file` is relative to the index's folder.
  EXPECT_EQ(config.scenario_files[0], dir / "exid" / "scenarios/r01_t1.yaml");
  EXPECT_EQ(config.scenario_files[1], dir / "exid" / "scenarios/r02_t4.yaml");
  ASSERT_EQ(config.scenario_sources.size(), 1u);
  const ScenarioSource& source = config.scenario_sources[0];
  EXPECT_EQ(source.kind, ScenarioSource::Kind::kIndex);
  EXPECT_EQ(source.text, "exid/index.csv");
  EXPECT_EQ(source.where, "tier != 'hard'");
  EXPECT_EQ(source.limit, 5);
  EXPECT_EQ(source.first, 0u);
  EXPECT_EQ(source.count, 2u);
}

TEST(ScenarioSelectionTest, GlobSelectsMatchingFilesSorted) {
  const fs::path dir = MakeDataset("glob");
  std::ofstream(dir / "exid/scenarios/notes.txt") << "not a scenario\n";
  fs::create_directories(dir / "exid/scenarios/r09_dir.yaml");  // a folder: not selected
  EXPECT_EQ(Select(dir, "  - exid/scenarios/*.yaml\n"),
            (Names{"r01_t1", "r01_t2", "r02_t3", "r02_t4"}));
  EXPECT_EQ(Select(dir, "  - exid/scenarios/r02_t?.yaml\n"), (Names{"r02_t3", "r02_t4"}));
  EXPECT_EQ(Select(dir, "  - \"exid/scenarios/r0[1]_*.yaml\"\n"), (Names{"r01_t1", "r01_t2"}));
  EXPECT_EQ(Select(dir, "  - exid/*/r01_t2.yaml\n"), (Names{"r01_t2"}));
  // Entries keep their order; a glob, then an index, then a plain path.
  EXPECT_EQ(Select(dir,
                   "  - exid/scenarios/r02_*.yaml\n"
                   "  - {index: exid/index.csv, where: location == 1 and tier == 'hard'}\n"
                   "  - exid/scenarios/r01_t1.yaml\n"),
            (Names{"r02_t3", "r02_t4", "r01_t2", "r01_t1"}));
  const ExperimentConfig config =
      LoadExperimentConfig(WriteConfig(dir, Config("  - exid/scenarios/r02_*.yaml\n")));
  EXPECT_EQ(config.scenario_files, (std::vector<fs::path>{dir / "exid/scenarios/r02_t3.yaml",
                                                          dir / "exid/scenarios/r02_t4.yaml"}));
  EXPECT_EQ(config.scenario_sources.at(0).kind, ScenarioSource::Kind::kGlob);
}

TEST(ScenarioSelectionTest, GlobInAFolderWithGlobCharactersMatchesOnlyThePattern) {
  const fs::path dir = MakeDataset("glob_[special]*");
  EXPECT_EQ(Select(dir, "  - exid/scenarios/r01_*.yaml\n"), (Names{"r01_t1", "r01_t2"}));
}

TEST(ScenarioSelectionTest, ManifestListsTheEffectiveFilesAndTheSelection) {
  const fs::path dir = MakeDataset("manifest");
  const ExperimentConfig selected =
      LoadExperimentConfig(WriteConfig(dir,
                                       Config("  - exid/scenarios/r02_*.yaml\n  - {index: "
                                              "exid/index.csv, where: location == 1, limit: 1}\n"),
                                       "selected.yaml"));
  const YAML::Node yaml = YAML::Load(ExperimentConfigToYaml(selected));
  ASSERT_EQ(yaml["scenarios"].size(), 3u);
  EXPECT_EQ(yaml["scenarios"][0].as<std::string>(), (dir / "exid/scenarios/r02_t3.yaml").string());
  EXPECT_EQ(yaml["scenarios"][2].as<std::string>(), (dir / "exid/scenarios/r01_t1.yaml").string());
  const YAML::Node selection = yaml["scenario_selection"];
  ASSERT_EQ(selection.size(), 2u);
  EXPECT_EQ(selection[0]["glob"].as<std::string>(), "exid/scenarios/r02_*.yaml");
  EXPECT_EQ(selection[0]["scenarios"].as<int>(), 2);
  EXPECT_EQ(selection[1]["index"].as<std::string>(), "exid/index.csv");
  EXPECT_EQ(selection[1]["where"].as<std::string>(), "location == 1");
  EXPECT_EQ(selection[1]["limit"].as<int>(), 1);
  EXPECT_EQ(selection[1]["scenarios"].as<int>(), 1);

  // The same files by plain paths: no selection in the manifest, and the same config hash (the
  // hash covers the scenarios' names and contents, not how they were chosen).
  const ExperimentConfig plain = LoadExperimentConfig(
      WriteConfig(dir,
                  Config("  - exid/scenarios/r02_t3.yaml\n  - exid/scenarios/r02_t4.yaml\n"
                         "  - exid/scenarios/r01_t1.yaml\n"),
                  "plain.yaml"));
  EXPECT_FALSE(YAML::Load(ExperimentConfigToYaml(plain))["scenario_selection"].IsDefined());
  EXPECT_EQ(ConfigHash(plain, 1, 1), ConfigHash(selected, 1, 1));
  ASSERT_EQ(plain.scenario_sources.size(), 3u);
  EXPECT_EQ(plain.scenario_sources[1].kind, ScenarioSource::Kind::kPath);
  EXPECT_EQ(plain.scenario_sources[1].first, 1u);
}

TEST(ScenarioSelectionTest, RunsTheSelectedScenariosEndToEnd) {
  const fs::path dir = MakeDataset("run");
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(
      dir,
      Config("  - {index: exid/index.csv, where: truck_bounds_gap == false and location == 2}\n")));
  RunnerOptions options;
  options.progress = false;
  options.jobs = 1;
  options.out_dir = dir / "results";
  RunExperiment(config, options);
  RunsTable runs = ReadRunsCsv(dir / "results" / "runs.csv");
  runs.SortByRunIndex();
  Names scenarios;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) scenarios.push_back(runs.Text(r, "scenario"));
  EXPECT_EQ(scenarios, (Names{"r02_t3", "r02_t4"}));
  const YAML::Node manifest = YAML::LoadFile((dir / "results" / "manifest.yaml").string());
  EXPECT_EQ(manifest["config"]["scenario_selection"][0]["where"].as<std::string>(),
            "truck_bounds_gap == false and location == 2");
  EXPECT_EQ(manifest["config"]["scenarios"].size(), 2u);
}

// ---- Errors: FILE:LINE: key 'scenarios[i]...': expected ..., got ... ----------------------------

struct ErrorCase {
  std::string entries;  // scenarios[1] (and on), after a good scenarios[0] on line 5
  int line;
  std::vector<std::string> parts;  // besides the file and line
};

TEST(ScenarioSelectionTest, EveryErrorNamesFileLineAndKey) {
  const fs::path dir = MakeDataset("errors");
  fs::create_directories(dir / "bad");
  std::ofstream(dir / "bad/missing_file.csv")
      << "scenario,file\nr01_t1,../exid/scenarios/r01_t1.yaml\n"
         "r05_t5,gone.yaml\n";
  std::ofstream(dir / "bad/wrong_name.csv")
      << "scenario,file\nwrong,../exid/scenarios/r01_t1.yaml\n";
  std::ofstream(dir / "bad/empty.csv") << "scenario,file,location\n";
  const std::string index = "{index: exid/index.csv, ";
  const std::vector<ErrorCase> cases = {
      {"  - " + index + "wher: location == 1}\n",
       6,
       {"key 'scenarios[1].wher': expected one of the keys index, where, limit, got an unknown "
        "key"}},
      {"  - {where: location == 1}\n",
       6,
       {"key 'scenarios[1].index': expected a value (the key is required), got no such key"}},
      {"  - {index: exid/no_index.csv}\n",
       6,
       {"key 'scenarios[1].index': expected an existing scenario index (a CSV file such as "
        "index.csv), got",
        "no_index.csv' (not found)"}},
      {"  - {index: exid}\n", 6, {"key 'scenarios[1].index'", "exid' (not a file)"}},
      {"  - " + index + "where: location = 1}\n",
       6,
       {"key 'scenarios[1].where': expected a filter over the columns of index.csv, got "
        "'location = 1' (column 10: expected '==' to compare, got a single '=')"}},
      {"  - " + index + "where: ''}\n",
       6,
       {"key 'scenarios[1].where'",
        "(column 1: expected a comparison such as 'location == 2', "
        "got an empty filter)"}},
      {"  - " + index + "where: locaton == 1 and tier == 'a'}\n",
       6,
       {"key 'scenarios[1].where': expected a filter over the columns of index.csv, got 'locaton "
        "== 1 and tier == 'a'' (column 1: unknown column 'locaton' (the columns of index.csv: "
        "scenario, file, location, tier, density_veh_per_km, front_gap_m, truck_bounds_gap))"}},
      {"  - " + index + "where: tier > 1}\n",
       6,
       {"key 'scenarios[1].where'",
        "(column 1: '>' compares numbers, got 'easy' in column 'tier' "
        "at",
        "index.csv:2)"}},
      {"  - " + index + "where: location == 9}\n",
       6,
       {"key 'scenarios[1].where': expected a filter that matches at least one of the 4 scenarios "
        "of index.csv, got 'location == 9', which matches none"}},
      // A block mapping: the line of its own key.
      {"  - index: exid/index.csv\n    limit: 3\n    where: location == 9\n",
       8,
       {"key 'scenarios[1].where'", "which matches none"}},
      {"  - " + index + "limit: 0}\n",
       6,
       {"key 'scenarios[1].limit': expected a number > 0, got '0'"}},
      {"  - " + index + "limit: all}\n",
       6,
       {"key 'scenarios[1].limit': expected an integer, got 'all'"}},
      {"  - {index: bad/empty.csv}\n",
       6,
       {"key 'scenarios[1].index': expected a scenario index with at least one scenario",
        "(no rows)"}},
      {"  - {index: bad/missing_file.csv}\n",
       6,
       {"key 'scenarios[1].index': expected an index whose scenario files exist, got",
        "gone.yaml' at missing_file.csv:3 (not found)"}},
      {"  - {index: bad/wrong_name.csv}\n",
       6,
       {"key 'scenarios[1].index': expected each row's scenario to be the name in its file, got "
        "'wrong' at wrong_name.csv:2 but 'r01_t1' in"}},
      {"  - exid/scenarios/*.yml\n",
       6,
       {"key 'scenarios[1]': expected a glob that matches at least one scenario file, got",
        "exid/scenarios/*.yml', which matches none"}},
      // Scenario names stay unique across entries.
      {"  - exid/scenarios/r02_*.yaml\n",
       6,
       {"key 'scenarios[1]': expected scenarios with distinct names, got a second scenario named "
        "'r02_t3' (",
        "r02_t3.yaml)"}},
      {"  - exid/scenarios/r01_t1.yaml\n  - " + index + "where: location == 2}\n",
       7,
       {"key 'scenarios[2]': expected scenarios with distinct names, got a second scenario named "
        "'r02_t3' (index.csv:4)"}},
      {"  - [exid/scenarios/r01_t1.yaml]\n",
       6,
       {"key 'scenarios[1]': expected a scenario file, a glob or a mapping {index: FILE, where: "
        "FILTER, limit: N}, got a sequence"}},
      {"  - ~\n", 6, {"key 'scenarios[1]': expected a scenario file, a glob", "got null"}},
  };
  for (const ErrorCase& c : cases) {
    SCOPED_TRACE(c.entries);
    const fs::path file = WriteConfig(dir, Config("  - exid/scenarios/r02_t3.yaml\n" + c.entries));
    try {
      LoadExperimentConfig(file);
      ADD_FAILURE() << "accepted";
    } catch (const yaml::YamlError& error) {
      const std::string message = error.what();
      EXPECT_EQ(message.rfind(file.string() + ":" + std::to_string(c.line) + ": ", 0), 0u)
          << message;
      EXPECT_EQ(error.line(), c.line) << message;
      for (const std::string& part : c.parts) {
        EXPECT_NE(message.find(part), std::string::npos)
            << "expected '" << part << "' in " << message;
      }
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
}

TEST(ScenarioSelectionTest, ABrokenIndexIsReportedAtItsOwnLine) {
  const fs::path dir = MakeDataset("broken_index");
  std::ofstream(dir / "exid/short.csv")
      << "scenario,file,location\nr01_t1,scenarios/r01_t1.yaml,1\n"
         "r01_t2,scenarios/r01_t2.yaml\n";
  const fs::path file = WriteConfig(dir, Config("  - {index: exid/short.csv}\n"));
  try {
    LoadExperimentConfig(file);
    FAIL() << "accepted";
  } catch (const yaml::YamlError& error) {
    EXPECT_EQ(std::string(error.what()),
              (dir / "exid/short.csv").string() +
                  ":3: expected 3 fields (one per column of the header), got 2");
  }
}

}  // namespace
}  // namespace merge
