#include "experiments/manifest.h"

#include <array>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <thread>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

namespace merge {
namespace {

std::string RunCommand(const std::string& command) {
  std::string output;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return output;
  std::array<char, 256> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe) != nullptr) output += buffer.data();
  pclose(pipe);
  while (!output.empty() && (output.back() == '\n' || output.back() == '\r')) output.pop_back();
  return output;
}

std::string BuildType() {
#ifdef NDEBUG
  return "Release";
#else
  return "Debug";
#endif
}

}  // namespace

std::string GitCommit() {
#ifdef MERGE_SOURCE_DIR
  const std::string dir = MERGE_SOURCE_DIR;
#else
  const std::string dir = ".";
#endif
  const std::string commit = RunCommand("git -C '" + dir + "' rev-parse HEAD 2>/dev/null");
  if (commit.empty()) return "unknown";
  const std::string dirty =
      RunCommand("git -C '" + dir + "' status --porcelain --untracked-files=no 2>/dev/null");
  return dirty.empty() ? commit : commit + "-dirty";
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown";
}

std::string NowIso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char buffer[64];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S%z", &local);
  return buffer;
}

ManifestWriter::ManifestWriter(std::filesystem::path file, const ExperimentConfig& config,
                               std::uint64_t seed, int runs, std::string config_hash,
                               long long experiment_runs, long long selected_runs,
                               SessionInfo session, bool resume)
    : file_(std::move(file)),
      config_yaml_(ExperimentConfigToYaml(config)),
      config_hash_(std::move(config_hash)),
      seed_(seed),
      runs_(runs),
      experiment_runs_(experiment_runs),
      selected_runs_(selected_runs),
      session_(std::move(session)),
      start_time_(NowIso8601()),
      git_commit_(GitCommit()),
      cpu_(CpuModel()),
      last_write_(std::chrono::steady_clock::now()) {
  if (resume && std::filesystem::exists(file_)) {
    try {
      const YAML::Node old = YAML::LoadFile(file_.string());
      if (old["sessions"] && old["sessions"].IsSequence()) {
        YAML::Emitter out;
        out << old["sessions"];
        previous_sessions_yaml_ = out.c_str();
      }
    } catch (const YAML::Exception&) {
      // An unreadable manifest of an interrupted session: its sessions are lost, runs.csv is not.
    }
  }
  Write(nullptr);
}

void ManifestWriter::RunDone(const RunFailure* failure) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++runs_done_;
  if (failure != nullptr) failures_.push_back(*failure);
  const auto now = std::chrono::steady_clock::now();
  if (now - last_write_ >= std::chrono::seconds(5)) {
    Write(nullptr);
    last_write_ = now;
  }
}

void ManifestWriter::Finish(const RunsTable& final_runs) {
  std::lock_guard<std::mutex> lock(mutex_);
  Write(&final_runs);
}

void ManifestWriter::Write(const RunsTable* final_runs) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "tool" << YAML::Value << "merge-bench run_experiment";
  out << YAML::Key << "config_hash" << YAML::Value << config_hash_;
  out << YAML::Key << "seed" << YAML::Value << seed_;
  out << YAML::Key << "runs_per_variant_and_scenario" << YAML::Value << runs_;
  out << YAML::Key << "experiment_runs" << YAML::Value << experiment_runs_;
  out << YAML::Key << "selected_runs" << YAML::Value << selected_runs_;
  out << YAML::Key << "shard" << YAML::Value
      << fmt::format("{}/{}", session_.shard_index + 1, session_.shard_count);
  out << YAML::Key << "status" << YAML::Value << (final_runs ? "finished" : "running");
  out << YAML::Key << "config" << YAML::Value << YAML::Load(config_yaml_);

  out << YAML::Key << "sessions" << YAML::Value << YAML::BeginSeq;
  if (!previous_sessions_yaml_.empty()) {
    for (const YAML::Node& old : YAML::Load(previous_sessions_yaml_)) out << old;
  }
  out << YAML::BeginMap;
  out << YAML::Key << "start_time" << YAML::Value << start_time_;
  out << YAML::Key << "end_time" << YAML::Value
      << (final_runs ? NowIso8601() : std::string("running"));
  out << YAML::Key << "git_commit" << YAML::Value << git_commit_;
  out << YAML::Key << "compiler" << YAML::Value << fmt::format("g++ {}", __VERSION__);
  out << YAML::Key << "build_type" << YAML::Value << BuildType();
  out << YAML::Key << "cpu" << YAML::Value << cpu_;
  out << YAML::Key << "hardware_threads" << YAML::Value << std::thread::hardware_concurrency();
  out << YAML::Key << "jobs" << YAML::Value << session_.jobs;
  out << YAML::Key << "isolate" << YAML::Value << session_.isolate;
  if (session_.isolate) {
    out << YAML::Key << "run_timeout_s" << YAML::Value
        << yaml::FormatDouble(session_.run_timeout_s);
  }
  out << YAML::Key << "planners" << YAML::Value << YAML::Flow << session_.planners;
  out << YAML::Key << "scenarios" << YAML::Value << YAML::Flow << session_.scenarios;
  out << YAML::Key << "runs_to_do" << YAML::Value << session_.runs_to_do;
  out << YAML::Key << "resumed_runs" << YAML::Value << session_.resumed_runs;
  out << YAML::Key << "runs_done" << YAML::Value << runs_done_;
  out << YAML::Key << "failures" << YAML::Value << YAML::BeginSeq;
  for (const RunFailure& f : failures_) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "run_index" << YAML::Value << f.run_index
        << YAML::Key << "variant" << YAML::Value << f.variant << YAML::Key << "scenario"
        << YAML::Value << f.scenario << YAML::Key << "run" << YAML::Value << f.run << YAML::Key
        << "outcome" << YAML::Value << f.outcome << YAML::Key << "detail" << YAML::Value
        << f.detail << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap << YAML::EndSeq;

  if (final_runs != nullptr) {
    out << YAML::Key << "runs" << YAML::Value << YAML::BeginSeq;
    for (std::size_t r = 0; r < final_runs->rows.size(); ++r) {
      out << YAML::Flow << YAML::BeginMap;
      for (const char* column : {"run_index", "variant", "scenario", "run", "observation_seed",
                                 "planner_seed", "traffic_seed", "outcome"}) {
        out << YAML::Key << column << YAML::Value << final_runs->Text(r, column);
      }
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  out << YAML::EndMap;
  const std::filesystem::path temporary = file_.string() + ".tmp";
  {
    std::ofstream stream(temporary, std::ios::trunc);
    stream << out.c_str() << '\n';
  }
  std::filesystem::rename(temporary, file_);
}

}  // namespace merge
