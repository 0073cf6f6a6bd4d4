// score_realism CONFIG.yaml RESULTS_DIR
// Scores the traffic of a results folder that run_experiment wrote with CONFIG (its traces) for
// realism: realism.csv and realism.md in RESULTS_DIR (experiments/realism_report.h), as the
// config key `realism: true` does at the end of a run.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "experiments/experiment_config.h"
#include "experiments/realism_report.h"

int main(int argc, char** argv) {
  CLI::App app{"merge-bench: the realism score of a results folder's traffic"};
  std::string config_file, results;
  app.add_option("config", config_file, "the experiment config the results were made with")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("results_dir", results, "the results folder (runs.csv, traces/)")
      ->required()
      ->check(CLI::ExistingDirectory);
  CLI11_PARSE(app, argc, argv);
  try {
    const merge::ExperimentConfig config = merge::LoadExperimentConfig(config_file);
    std::vector<std::shared_ptr<const merge::LoadedScenario>> scenarios;
    merge::RecordingCache recordings;
    for (const merge::ScenarioSpec& spec : config.scenarios) {
      scenarios.push_back(merge::LoadedScenario::Load(spec, &recordings));
    }
    merge::WriteRealism(scenarios, results);
    std::cout << (std::filesystem::path(results) / "realism.md").string() << "\n";
  } catch (const std::exception& error) {
    std::cerr << "score_realism: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
