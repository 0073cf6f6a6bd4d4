// run_experiment CONFIG.yaml... [--out DIR] [--runs N] [--seed S] [--planners a,b]
//                [--scenarios x,y] [--jobs N] [--resume] [--isolate [--run-timeout S]]
//                [--shard K/N] [--reference NAME]
// Runs every planner variant of each config on every scenario for N seeded runs; each config into
// its own results folder (results/<config name>/ unless --out, which then gets one subfolder per
// config when several are given). See experiments/runner.h.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "experiments/experiment_config.h"
#include "experiments/runner.h"
#include "experiments/tables.h"

int main(int argc, char** argv) {
  CLI::App app{"merge-bench: run planners on merging scenarios and write result tables"};
  std::vector<std::string> configs;
  std::string out, shard, reference;
  std::optional<int> runs;
  std::optional<std::uint64_t> seed;
  std::optional<double> run_timeout;
  std::vector<std::string> planners, scenarios;
  int jobs = 0;
  bool progress = false, quiet = false, resume = false, isolate = false, dry_run = false;
  bool report = false;
  // No CLI::ExistingFile check: a missing config is reported by the config loader, as one
  // "run_experiment: FILE: cannot open the file" line like every other bad input.
  app.add_option("configs", configs, "experiment configs (YAML)")->required();
  app.add_option("--out", out, "results folder (default results/<config name>)");
  app.add_option("--runs", runs, "runs per planner variant and scenario (overrides the config)");
  app.add_option("--seed", seed, "experiment seed (overrides the config)");
  app.add_option("--planners", planners, "only these planner entries or variant names")
      ->delimiter(',');
  app.add_option("--scenarios", scenarios, "only these scenario names")->delimiter(',');
  app.add_option("--jobs,-j", jobs, "parallel runs (default: every core, " +
                                        std::to_string(std::thread::hardware_concurrency()) + ")")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--resume", resume,
               "keep the runs already in runs.csv (same config hash) and do the rest");
  app.add_flag(
      "--isolate", isolate,
      "run each run in a child process: a crash or hang becomes planner_crash / planner_hang");
  app.add_option("--run-timeout", run_timeout,
                 "with --isolate: hard wall-clock limit per run in seconds (default max(60, 10 x "
                 "scenario duration x max(1, budget / period)))")
      ->check(CLI::PositiveNumber);
  app.add_option("--shard", shard,
                 "only the runs of shard K of N (K/N, 1-based): run_index % N == K-1");
  app.add_option("--reference", reference, "compare.md reference variant (default: the config's)");
  app.add_flag("--dry-run", dry_run,
               "load and check the configs, list the variants and runs, run nothing");
  app.add_flag("--progress", progress, "progress on stderr even when it is not a terminal");
  app.add_flag("--quiet", quiet, "no progress output");
  app.add_flag(
      "--report", report,
      "also write <results>/report.html (make_report: tables, figures, replay of any run)");
  CLI11_PARSE(app, argc, argv);

  merge::RunnerOptions options;
  try {
    if (!shard.empty())
      std::tie(options.shard_index, options.shard_count) = merge::ParseShard(shard);
  } catch (const std::exception& error) {
    std::cerr << "run_experiment: " << error.what() << '\n';
    return 2;
  }
  // Validate every config before running any, so a typo in the third file does not surface
  // after the first two have run for an hour: the configs, their scenarios, and every scenario's
  // map and target lanelet (maps are otherwise read only when a scenario's first run starts).
  std::vector<merge::ExperimentConfig> loaded;
  try {
    for (const std::string& file : configs) loaded.push_back(merge::LoadExperimentConfig(file));
    for (const merge::ExperimentConfig& config : loaded) merge::CheckScenarioMaps(config.scenarios);
  } catch (const std::exception& error) {
    std::cerr << "run_experiment: " << error.what() << '\n';
    return 2;
  }
  if (dry_run) {
    for (const merge::ExperimentConfig& config : loaded) {
      const int n = runs.value_or(config.runs);
      std::cout << config.file.string() << ": " << config.name << ", config hash "
                << merge::ConfigHash(config, n, seed.value_or(config.seed)) << ", "
                << config.scenarios.size() << " scenarios x " << config.variants.size()
                << " variants x " << n << " runs = "
                << config.scenarios.size() * config.variants.size() * n << " runs\n";
      for (const merge::PlannerVariant& variant : config.variants)
        std::cout << "  " << variant.name << '\n';
    }
    return 0;
  }
  for (const merge::ExperimentConfig& config : loaded) {
    if (!out.empty()) {
      options.out_dir = loaded.size() > 1 ? std::filesystem::path(out) / config.name
                                          : std::filesystem::path(out);
    }
    options.runs = runs;
    options.seed = seed;
    options.planners = planners;
    options.scenarios = scenarios;
    options.jobs = jobs;
    options.resume = resume;
    options.isolate = isolate;
    options.run_timeout_s = run_timeout;
    options.reference = reference;
    // Progress goes to a terminal; into a log only when asked for (--progress).
    options.progress = !quiet && (progress || isatty(fileno(stderr)) != 0);
    try {
      const std::filesystem::path folder = merge::RunExperiment(config, options);
      std::cout << "results: " << folder.string()
                << " (runs.csv, summary.md/.csv/.tex, compare.md/.csv/.tex, failures.md/.csv, "
                   "manifest.yaml"
                << (config.write_traces ? ", traces/" : "") << ")\n\n"
                << merge::SummaryMarkdown(merge::Summarize(merge::ReadRunsCsv(folder / "runs.csv")))
                << '\n';
      if (report) {
        // make_report sits beside this binary (a CMake-generated wrapper of make_report.py).
        const std::filesystem::path tool =
            std::filesystem::canonical("/proc/self/exe").parent_path() / "make_report";
        const std::string command = fmt::format("'{}' '{}'", tool.string(), folder.string());
        if (std::system(command.c_str()) != 0) {
          std::cerr << "run_experiment: " << command << " failed\n";
          return 1;
        }
      }
    } catch (const std::exception& error) {
      std::cerr << "run_experiment: " << config.file.string() << ": " << error.what() << '\n';
      return 1;
    }
  }
  return 0;
}
