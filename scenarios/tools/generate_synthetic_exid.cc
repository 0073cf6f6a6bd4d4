// generate_synthetic_exid: writes the synthetic ExiD-format dataset that merge-bench ships
// (the real ExiD data cannot be redistributed): the lanelet2 map of location 7 and the three
// recordings of the paper's scenarios, plus one scenario YAML per recording (its fields found by
// the merge miner, scenarios/mining/merge_miner.h).
//
//   generate_synthetic_exid --out /tmp/exid                 # scenario files in /tmp/exid/scenarios
//   generate_synthetic_exid --out data/exid_synthetic --scenarios configs/scenarios   # the shipped
//
// Scenario files go next to the data written (<out>/scenarios) unless --scenarios names a folder
// (--scenarios '' writes none): the checkout's configs/scenarios is only rewritten when asked.
//
// Deterministic: rerunning with the same --seed rewrites every file byte for byte.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <exception>
#include <filesystem>
#include <fstream>

#include "scenarios/synthetic/paper_scenarios.h"

namespace fs = std::filesystem;
namespace syn = merge::synthetic;

int main(int argc, char** argv) {
  CLI::App app{"Writes the synthetic ExiD-format location and the paper's three recordings"};
  std::string out = "data/exid_synthetic";
  std::string scenarios_dir;
  bool no_scenarios = false;
  syn::GeneratorParams params;
  app.add_option("--out", out, "dataset root to write (data/ and maps/ below it)");
  app.add_option("--scenarios", scenarios_dir,
                 "folder for scenario1.yaml .. scenario3.yaml (default: <out>/scenarios)");
  app.add_flag("--no-scenarios", no_scenarios, "write no scenario files");
  app.add_option("--seed", params.seed, "base seed of the traffic simulation");
  app.add_flag("--verbose", params.verbose, "print why simulation attempts were rejected");
  CLI11_PARSE(app, argc, argv);
  if (scenarios_dir.empty()) scenarios_dir = (fs::path(out) / "scenarios").string();
  if (no_scenarios) scenarios_dir.clear();
  try {
    const syn::SyntheticLocation location;
    const fs::path map_path = syn::MapPathIn(out, location.params());
    syn::WriteLanelet2Osm(location, map_path);
    fmt::print("{}: {} nodes, {} ways, {} lanelets\n", map_path.string(), location.nodes().size(),
               location.ways().size(), location.lanelets().size());
    int index = 0;
    for (const syn::SyntheticScenario& spec : syn::PaperScenarios()) {
      ++index;
      const syn::GeneratedRecording generated = syn::GenerateRecording(location, spec, params);
      merge::WriteRecording(generated.recording, fs::path(out) / "data", spec.recording_id);
      fmt::print("recording {} ({}): {} tracks, {} rows\n  {}\n", spec.recording_id, spec.name,
                 generated.recording.tracks().size(), generated.recording.num_rows(),
                 generated.summary.Describe());
      if (!scenarios_dir.empty()) {
        const fs::path yaml = fs::path(scenarios_dir) / fmt::format("scenario{}.yaml", index);
        fs::create_directories(yaml.parent_path());
        const std::string dataset_dir =
            fs::absolute(out).lexically_normal().lexically_relative(
                fs::absolute(scenarios_dir).lexically_normal()).generic_string();
        std::ofstream file(yaml, std::ios::binary | std::ios::trunc);
        file << syn::ScenarioYaml(location, spec, generated, dataset_dir);
        if (!file) throw std::runtime_error("cannot write " + yaml.string());
        fmt::print("  {}\n", yaml.string());
      }
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "generate_synthetic_exid: {}\n", e.what());
    return 1;
  }
  return 0;
}
