// plot_results on a small result: every figure (time-lapse and inputs per scenario and planner
// variant, box plots, planning-time CDF) exists as PNG and PDF and is not blank.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "tests/experiments/experiments_test_util.h"

namespace merge {
namespace {

using testing::ReadText;
using testing::Shell;
using testing::ShippedScenario;
using testing::TempDir;
using testing::ToolsDir;
using testing::WriteConfig;

// Loads each PNG with matplotlib and requires real content: pixel values that vary and at least
// 1 % of the pixels far from the background white.
constexpr const char* kCheckPng = R"PY(
import sys
import matplotlib.image as mpimg
bad = []
for path in sys.argv[1:]:
    img = mpimg.imread(path)[..., :3]
    inked = (img.min(axis=2) < 0.8).mean()
    if img.std() < 0.02 or inked < 0.01:
        bad.append(f"{path}: std {img.std():.4f}, inked {inked:.4f}")
print("\n".join(bad) if bad else "ok")
sys.exit(1 if bad else 0)
)PY";

TEST(PlotResultsTest, EveryFigureExistsAndIsNotBlank) {
  const std::filesystem::path tool = ToolsDir() / "plot_results";
  ASSERT_TRUE(std::filesystem::exists(tool)) << tool << " (configure the build)";
  const auto dir = TempDir("plots");
  const ExperimentConfig config = LoadExperimentConfig(WriteConfig(
      dir, "name: plots\nseed: 9\nruns: 2\nwrite_traces: true\nscenarios: [" + ShippedScenario(3) +
               "]\nplanners:\n  - {name: human, type: human}\n  - {name: idm_mobil, type: "
               "idm_mobil, control_period_s: 0.2}\nsweep:\n  parameters:\n"
               "    - {planner: idm_mobil, param: keep_min_gap_m, values: [0.1]}\n"));
  RunnerOptions options;
  options.progress = false;
  options.out_dir = dir / "results";
  RunExperiment(config, options);

  ASSERT_EQ(Shell(tool.string() + " " + (dir / "results").string(), dir / "plot.log"), 0)
      << ReadText(dir / "plot.log");
  std::vector<std::string> names = {"box_merge_time", "box_min_ttc", "cdf_plan_time"};
  for (const PlannerVariant& v : config.variants) {
    names.push_back("timelapse_scenario3_let_pass_" + TraceStem(v.name));
    names.push_back("inputs_scenario3_let_pass_" + TraceStem(v.name));
  }
  std::string pngs;
  for (const std::string& name : names) {
    const auto png = dir / "results" / "figures" / (name + ".png");
    const auto pdf = dir / "results" / "figures" / (name + ".pdf");
    ASSERT_TRUE(std::filesystem::exists(png)) << png;
    ASSERT_TRUE(std::filesystem::exists(pdf)) << pdf;
    EXPECT_EQ(ReadText(pdf).substr(0, 5), "%PDF-") << pdf;
    EXPECT_GT(std::filesystem::file_size(pdf), 2000u) << pdf;
    pngs += " '" + png.string() + "'";
  }
  WriteConfig(dir, kCheckPng, "check_png.py");
  EXPECT_EQ(Shell("if [ -x /usr/bin/python3 ]; then P=/usr/bin/python3; else P=python3; fi; $P " +
                      (dir / "check_png.py").string() + pngs,
                  dir / "check.log"),
            0)
      << ReadText(dir / "check.log");
}

}  // namespace
}  // namespace merge
