// The README's two commands for running the paper's planners on every mined merge:
//   mine_merges DATASET --out merges/exid   and   run_experiment configs/exid_merges.yaml
// checked on the shipped dataset in a temporary copy of the repository's layout.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "experiments/experiment_config.h"
#include "tests/experiments/experiments_test_util.h"
#include "scenarios/scenario.h"

namespace merge {
namespace {

namespace fs = std::filesystem;
const fs::path kSource = MERGE_SOURCE_DIR;

fs::path MineMergesTool() {
  return fs::canonical("/proc/self/exe").parent_path().parent_path() / "scenarios" / "tools" /
         "mine_merges";
}

using testing::ReadText;

TEST(ExidMergesConfigTest, MinedShippedDatasetRunsThroughTheConfig) {
  const fs::path root = fs::path(::testing::TempDir()) / "exid_merges_config_test";
  fs::remove_all(root);
  fs::create_directories(root / "configs");
  fs::copy_file(kSource / "configs" / "exid_merges.yaml", root / "configs" / "exid_merges.yaml");
  const fs::path log = root / "mine.log";
  ASSERT_EQ(testing::Shell(fmt::format("'{}' '{}' --out '{}'", MineMergesTool().string(),
                                       (kSource / "data" / "exid_synthetic").string(),
                                       (root / "merges" / "exid").string()),
                           log),
            0)
      << ReadText(log);
  EXPECT_NE(ReadText(log).find("3 recordings, 3 ramp tracks, 3 merges"), std::string::npos)
      << ReadText(log);

  const ExperimentConfig config = LoadExperimentConfig(root / "configs" / "exid_merges.yaml");
  ASSERT_EQ(config.scenarios.size(), 3u);
  EXPECT_EQ(config.variants.size(), 6u);  // the paper experiment's six planners
  for (int i = 0; i < 3; ++i) {
    const ScenarioSpec paper = LoadScenario(kSource / "configs" / "scenarios" /
                                            ("scenario" + std::to_string(i + 1) + ".yaml"));
    const ScenarioSpec& mined = config.scenarios[i];
    EXPECT_EQ(mined.name, fmt::format("r{}_t{}", paper.recording_id, paper.ego_track_id));
    EXPECT_EQ(mined.dataset_dir, paper.dataset_dir);
    EXPECT_EQ(mined.recording_id, paper.recording_id);
    EXPECT_EQ(mined.ego_track_id, paper.ego_track_id);
    EXPECT_EQ(mined.start_frame, paper.start_frame);
    EXPECT_EQ(mined.duration_s, paper.duration_s);
    EXPECT_EQ(mined.target_lanelet_id, paper.target_lanelet_id);
  }
  fs::remove_all(root);
}

TEST(ExidMergesConfigTest, MineMergesReportsABadDatasetAndRecordingList) {
  const fs::path root = fs::path(::testing::TempDir()) / "exid_merges_bad";
  fs::create_directories(root);
  const fs::path log = root / "mine.log";
  EXPECT_NE(testing::Shell(fmt::format("'{}' '{}' --out '{}'", MineMergesTool().string(),
                                       (root / "nowhere").string(), (root / "out").string()),
                           log),
            0);
  EXPECT_NE(ReadText(log).find("mine_merges: "), std::string::npos) << ReadText(log);
  EXPECT_NE(testing::Shell(fmt::format("'{}' '{}' --recordings 9x --out '{}'",
                                       MineMergesTool().string(),
                                       (kSource / "data" / "exid_synthetic").string(),
                                       (root / "out").string()),
                           log),
            0);
  EXPECT_NE(ReadText(log).find("'9x' is not a recording id or range"), std::string::npos)
      << ReadText(log);
  fs::remove_all(root);
}

}  // namespace
}  // namespace merge
