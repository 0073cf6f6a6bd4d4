// generate_suite: the scenario suite (scenarios/suite/suite.h) into a cache folder: 8 generated
// locations x 4 traffic regimes as ExiD-format recordings, every merge in them a scenario with
// its tier, index.csv and manifest.txt.
//
//   generate_suite [--out cache/suite] [--check configs/suite/manifest.txt] [--threads N]
//   generate_suite --write-manifest configs/suite/manifest.txt   (after a deliberate change)

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "scenarios/mining/merge_miner.h"
#include "scenarios/suite/suite.h"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  CLI::App app{"Generates the scenario suite (locations x traffic regimes) into a cache folder"};
  std::string out = "cache/suite";
  std::string check;
  std::string write_manifest;
  merge::suite::SuiteParams params;
  app.add_option("--out", out, "cache folder (dataset/, scenarios/, manifest.txt)");
  app.add_option("--check", check,
                 "compare the generated files with this committed manifest (non-zero exit if "
                 "they differ)");
  app.add_option("--write-manifest", write_manifest, "copy the new manifest.txt here");
  app.add_option("--threads", params.threads, "recordings generated in parallel (0: every core)")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  params.progress = [](const std::string& line) { fmt::print(stderr, "{}\n", line); };
  try {
    if (!check.empty() && !write_manifest.empty() &&
        fs::weakly_canonical(check) == fs::weakly_canonical(write_manifest)) {
      throw std::runtime_error("--check and --write-manifest name the same file; the check "
                               "would compare the new manifest with itself");
    }
    // The lock the experiments' first use takes (scenarios/suite/suite.h).
    const merge::suite::SuiteCacheLock lock(out);
    const merge::suite::SuiteBuildResult result = merge::suite::BuildSuite(out, params);
    fmt::print("{} recordings, {} ramp tracks, {} scenarios in {:.1f} s -> {}\n",
               result.recordings, result.ramp_tracks, result.scenarios, result.seconds,
               (fs::path(out) / "scenarios" / "index.csv").string());
    for (int r = 0; r < merge::mining::kNumSkipReasons; ++r) {
      fmt::print("  skipped {:<24} {}\n",
                 merge::mining::ToString(static_cast<merge::mining::SkipReason>(r)),
                 result.skipped[r]);
    }
    if (!check.empty()) {
      std::ifstream in(check, std::ios::binary);
      if (!in) throw std::runtime_error("cannot read " + check);
      const std::string expected((std::istreambuf_iterator<char>(in)),
                                 std::istreambuf_iterator<char>());
      const auto differences = merge::suite::CompareManifest(expected, out);
      for (const std::string& d : differences) fmt::print(stderr, "differs: {}\n", d);
      if (!differences.empty()) {
        fmt::print(stderr, "generate_suite: {} files differ from {}\n", differences.size(),
                   check);
        return 1;
      }
      fmt::print("every file matches {}\n", check);
    }
    if (!write_manifest.empty()) {
      fs::copy_file(fs::path(out) / "manifest.txt", write_manifest,
                    fs::copy_options::overwrite_existing);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "generate_suite: {}\n", e.what());
    return 1;
  }
  return 0;
}
