// mine_merges: every on-ramp merge of an ExiD-format dataset as a scenario.
//
//   mine_merges DATASET_DIR [--recordings LIST] [--out DIR] [--lead-s S] [--min-duration-s S]
//               [--margin-s S] [--quiet]
//
// DATASET_DIR holds data/XX_tracks.csv, XX_tracksMeta.csv, XX_recordingMeta.csv and
// maps/lanelet2/ (the real exiD download, the shipped data/exid_synthetic, or a generated one).
// Writes DIR/<scenario>.yaml per merge (scenarios/scenario.h; dataset_dir relative to DIR) and
// DIR/index.csv, one row per scenario (columns: scenarios/mining/merge_miner.h IndexColumns),
// and prints per recording the merges found and the ramp tracks skipped, by reason. The rules
// (what a merge is, start and end frames, every feature) are in scenarios/mining/merge_miner.h.
// LIST: recording ids and ranges, e.g. "0-17,30,93".
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "utilities/file_io.h"
#include "scenarios/mining/merge_miner.h"

namespace fs = std::filesystem;
namespace mining = merge::mining;

namespace {

std::vector<int> ParseRecordingList(const std::string& text) {
  std::vector<int> ids;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    if (item.empty()) continue;
    const std::size_t dash = item.find('-');
    try {
      std::size_t used = 0;
      if (dash == std::string::npos) {
        ids.push_back(std::stoi(item, &used));
        if (used != item.size()) throw std::invalid_argument(item);
      } else {
        const int from = std::stoi(item.substr(0, dash));
        const int to = std::stoi(item.substr(dash + 1), &used);
        if (used != item.size() - dash - 1 || to < from) throw std::invalid_argument(item);
        for (int id = from; id <= to; ++id) ids.push_back(id);
      }
    } catch (const std::exception&) {
      throw std::invalid_argument(fmt::format(
          "--recordings: '{}' is not a recording id or range (expected e.g. 0-17,30,93)", item));
    }
  }
  return ids;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Writes one scenario per on-ramp merge of an ExiD-format dataset, plus index.csv"};
  std::string dataset;
  std::string recordings;
  std::string out = "merges";
  bool quiet = false;
  mining::MinerParams params;
  app.add_option("DATASET_DIR", dataset, "dataset root (holds data/ and maps/)")->required();
  app.add_option("--recordings", recordings,
                 "recording ids and ranges, e.g. 0-17,30 (default: all)");
  app.add_option("--out", out, "folder for the scenario YAMLs and index.csv");
  app.add_option("--lead-s", params.lead_s,
                 "start at most this long before the human's lane change [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--min-duration-s", params.min_duration_s,
                 "skip scenarios shorter than this [s]")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--duration-step-s", params.duration_step_s,
                 "round durations up to multiples of this (0: exact) [s]")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--margin-s", params.margin_s,
                 "keep this long after the human passes the taper's end [s]")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--quiet", quiet, "print only the totals");
  CLI11_PARSE(app, argc, argv);

  try {
    const std::vector<int> ids =
        recordings.empty() ? mining::DatasetRecordingIds(dataset) : ParseRecordingList(recordings);
    if (ids.empty()) {
      throw std::runtime_error(fmt::format("{}: no recordings (no data/XX_tracks.csv)", dataset));
    }
    fs::create_directories(out);
    const fs::path out_abs = fs::absolute(out).lexically_normal();
    const fs::path dataset_abs = fs::absolute(dataset).lexically_normal();
    // Relative when the two share a folder below the root (the pair can move together).
    const fs::path relative = dataset_abs.lexically_relative(out_abs);
    const auto top = [](const fs::path& path) {
      const fs::path below_root = path.relative_path();
      return below_root.empty() ? fs::path() : *below_root.begin();
    };
    const bool share_folder = !top(out_abs).empty() && top(dataset_abs) == top(out_abs);
    const std::string dataset_dir = relative.empty() || !share_folder
                                        ? dataset_abs.generic_string()
                                        : relative.generic_string();

    mining::DatasetMiner miner(dataset, params);
    std::string index;
    for (std::size_t i = 0; i < mining::IndexColumns().size(); ++i) {
      index += (i > 0 ? "," : "") + mining::IndexColumns()[i];
    }
    index += '\n';
    std::map<mining::SkipReason, int> skipped;
    int ramp_tracks = 0;
    int merges = 0;
    const auto begin = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const mining::RecordingMergeResult result = miner.Mine(ids[k]);
      ramp_tracks += result.ramp_tracks;
      for (const auto& [reason, count] : result.skipped) skipped[reason] += count;
      for (const mining::MergeRecord& merge : result.merges) {
        const std::string name = merge.ScenarioName();
        const std::string file = name + ".yaml";
        const std::string description = fmt::format(
            "mined: recording {}, track {} ({}), lane change after {:.1f} s", merge.recording_id,
            merge.ego_track_id, merge.ego_class, merge.human_merge_time_s);
        merge::WriteFileAtomically(
            out_abs / file, mining::MergeScenarioYaml(merge, name, description, dataset_dir));
        index += mining::IndexRow(merge, file) + '\n';
        ++merges;
      }
      if (!quiet) {
        std::string reasons;
        for (const auto& [reason, count] : result.skipped) {
          reasons += fmt::format(" {} {}", mining::ToString(reason), count);
        }
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
        fmt::print(stderr, "[{}/{}] recording {:02d}: {} ramp tracks, {} merges{}{} ({:.1f} s)\n",
                   k + 1, ids.size(), ids[k], result.ramp_tracks, result.merges.size(),
                   reasons.empty() ? "" : "; skipped:", reasons, elapsed);
      }
    }
    merge::WriteFileAtomically(out_abs / "index.csv", index);
    fmt::print("{} recordings, {} ramp tracks, {} merges -> {}\n", ids.size(), ramp_tracks, merges,
               (out_abs / "index.csv").string());
    for (int r = 0; r < mining::kNumSkipReasons; ++r) {
      const auto reason = static_cast<mining::SkipReason>(r);
      fmt::print("  skipped {:<24} {}\n", mining::ToString(reason), skipped[reason]);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "mine_merges: {}\n", e.what());
    return 1;
  }
  return 0;
}
