#include "experiments/shard_results.h"

#include <map>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "experiments/manifest.h"
#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "experiments/tables.h"

namespace merge {
namespace {

struct Shard {
  std::filesystem::path dir;
  YAML::Node manifest;
  RunsTable runs;
  int index = 0;  // 0-based K - 1
  int count = 1;
};

Shard ReadShard(const std::filesystem::path& dir) {
  Shard shard;
  shard.dir = dir;
  const std::filesystem::path manifest = dir / "manifest.yaml";
  if (!std::filesystem::exists(dir / "runs.csv") || !std::filesystem::exists(manifest)) {
    throw std::runtime_error(dir.string() +
                             ": not a results folder (needs runs.csv and manifest.yaml)");
  }
  try {
    shard.manifest = YAML::LoadFile(manifest.string());
  } catch (const YAML::Exception& error) {
    throw std::runtime_error(manifest.string() + ": " + error.what());
  }
  if (!shard.manifest["status"] || shard.manifest["status"].as<std::string>() != "finished") {
    throw std::runtime_error(dir.string() +
                             ": the shard did not finish (manifest status is not 'finished'); "
                             "run it again with --resume first");
  }
  if (!shard.manifest["config_hash"] || !shard.manifest["shard"]) {
    throw std::runtime_error(manifest.string() +
                             ": no config_hash / shard (not written by run_experiment?)");
  }
  std::tie(shard.index, shard.count) = ParseShard(shard.manifest["shard"].as<std::string>());
  shard.runs = ReadRunsCsv(dir / "runs.csv");
  return shard;
}

void CopyTree(const std::filesystem::path& from, const std::filesystem::path& to) {
  if (!std::filesystem::exists(from)) return;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(from)) {
    const std::filesystem::path target = to / std::filesystem::relative(entry.path(), from);
    if (entry.is_directory()) {
      std::filesystem::create_directories(target);
      continue;
    }
    // The per-scenario files (lanes, others, recorded ego) are the same in every shard.
    if (std::filesystem::exists(target)) continue;
    std::filesystem::create_directories(target.parent_path());
    std::error_code error;
    std::filesystem::create_hard_link(entry.path(), target, error);
    if (error) std::filesystem::copy_file(entry.path(), target);
  }
}

}  // namespace

MergeReport MergeResults(const std::filesystem::path& out_dir,
                         const std::vector<std::filesystem::path>& shard_dirs) {
  if (shard_dirs.empty()) throw std::runtime_error("merge_results: no shard folders given");
  std::vector<Shard> shards;
  for (const std::filesystem::path& dir : shard_dirs) {
    if (std::filesystem::exists(out_dir) && std::filesystem::equivalent(dir, out_dir)) {
      throw std::runtime_error(dir.string() + " is the output folder; merge into another folder");
    }
    shards.push_back(ReadShard(dir));
  }
  MergeReport report;
  report.config_hash = shards.front().manifest["config_hash"].as<std::string>();
  report.shard_count = shards.front().count;
  RunsTable merged;
  merged.header = shards.front().runs.header;
  std::map<std::string, std::string> origin;  // run_index -> folder
  std::set<int> given;
  for (const Shard& shard : shards) {
    const std::string hash = shard.manifest["config_hash"].as<std::string>();
    if (hash != report.config_hash) {
      throw std::runtime_error(fmt::format(
          "shards of different configs: {} has config hash {}, {} has {}; refusing to merge",
          shards.front().dir.string(), report.config_hash, shard.dir.string(), hash));
    }
    if (shard.count != report.shard_count) {
      throw std::runtime_error(fmt::format("{} is shard {}/{}, {} is one of {}; refusing to merge",
                                           shard.dir.string(), shard.index + 1, shard.count,
                                           shards.front().dir.string(), report.shard_count));
    }
    if (shard.runs.header != merged.header) {
      throw std::runtime_error(shard.dir.string() + "/runs.csv has other columns than " +
                               shards.front().dir.string() + "/runs.csv");
    }
    if (!given.insert(shard.index).second) {
      throw std::runtime_error(fmt::format("shard {}/{} given twice ({})", shard.index + 1,
                                           shard.count, shard.dir.string()));
    }
    report.shards_given.push_back(shard.index + 1);
    report.expected_runs +=
        shard.manifest["selected_runs"] ? shard.manifest["selected_runs"].as<long long>() : 0;
    for (std::size_t r = 0; r < shard.runs.rows.size(); ++r) {
      if (shard.runs.Text(r, "config_hash") != report.config_hash) {
        throw std::runtime_error(fmt::format(
            "{}/runs.csv row {} has config hash {}, its manifest {}", shard.dir.string(), r + 2,
            shard.runs.Text(r, "config_hash"), report.config_hash));
      }
      const std::string& index = shard.runs.Text(r, "run_index");
      const auto [it, inserted] = origin.emplace(index, shard.dir.string());
      if (!inserted) {
        throw std::runtime_error(fmt::format("run_index {} is in {} and in {}; refusing to merge",
                                             index, it->second, shard.dir.string()));
      }
      merged.rows.push_back(shard.runs.rows[r]);
    }
  }
  merged.SortByRunIndex();
  report.runs = static_cast<long long>(merged.rows.size());
  report.complete = static_cast<int>(given.size()) == report.shard_count &&
                    report.runs == report.expected_runs;

  std::filesystem::create_directories(out_dir);
  WriteRunsCsv(merged, out_dir / "runs.csv");
  for (const Shard& shard : shards) CopyTree(shard.dir / "traces", out_dir / "traces");

  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "tool" << YAML::Value << "merge-bench merge_results";
  out << YAML::Key << "config_hash" << YAML::Value << report.config_hash;
  out << YAML::Key << "status" << YAML::Value << "finished";
  out << YAML::Key << "merged_at" << YAML::Value << NowIso8601();
  out << YAML::Key << "shard_count" << YAML::Value << report.shard_count;
  out << YAML::Key << "runs" << YAML::Value << report.runs;
  out << YAML::Key << "expected_runs" << YAML::Value << report.expected_runs;
  out << YAML::Key << "complete" << YAML::Value << report.complete;
  out << YAML::Key << "config" << YAML::Value << shards.front().manifest["config"];
  out << YAML::Key << "shards" << YAML::Value << YAML::BeginSeq;
  std::set<std::string> commits;
  for (const Shard& shard : shards) {
    out << YAML::BeginMap;
    out << YAML::Key << "dir" << YAML::Value << std::filesystem::absolute(shard.dir).string();
    out << YAML::Key << "shard" << YAML::Value << shard.manifest["shard"].as<std::string>();
    out << YAML::Key << "runs" << YAML::Value << shard.runs.rows.size();
    out << YAML::Key << "sessions" << YAML::Value << shard.manifest["sessions"];
    out << YAML::EndMap;
    for (const YAML::Node& session : shard.manifest["sessions"]) {
      if (session["git_commit"]) commits.insert(session["git_commit"].as<std::string>());
    }
  }
  out << YAML::EndSeq;
  out << YAML::Key << "git_commits" << YAML::Value << YAML::Flow
      << std::vector<std::string>(commits.begin(), commits.end());
  out << YAML::EndMap;
  WriteFileAtomically(out_dir / "manifest.yaml", std::string(out.c_str()) + "\n");
  MakeTables(out_dir);
  return report;
}

}  // namespace merge
