// compare_protocols OUT_DIR NAME=RESULTS_DIR NAME=RESULTS_DIR [...] [--realism NAME=DIR ...]
// The verdict across traffic protocols (experiments/protocol_verdict.h): each RESULTS_DIR is one
// protocol's run of the same planners on the same scenarios (e.g. configs/suite_test.yaml,
// suite_test_hybrid.yaml, suite_test_reactive.yaml); --realism names the folder whose
// realism.csv scored that protocol's traffic (configs/realism/). Writes OUT_DIR/verdict.md and
// verdict.csv, and the same into the headline protocol's folder (make_report opens that
// folder's report with the verdict); prints the headline protocol.
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "experiments/protocol_verdict.h"

namespace {

// "name=path" -> {name, path}; throws naming the argument when it has no '='.
std::pair<std::string, std::string> Split(const std::string& argument, const char* what) {
  const std::size_t eq = argument.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == argument.size()) {
    throw std::invalid_argument(fmt::format(
        "{} '{}': expected NAME=FOLDER, e.g. replay=results/suite_test", what, argument));
  }
  return {argument.substr(0, eq), argument.substr(eq + 1)};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"merge-bench: the verdict across traffic protocols (rank agreement, headline)"};
  std::string out_dir;
  std::vector<std::string> protocol_args, realism_args;
  int resamples = 2000;
  app.add_option("out_dir", out_dir, "where verdict.md and verdict.csv go")->required();
  app.add_option("protocols", protocol_args, "NAME=RESULTS_DIR, one per protocol (at least two)")
      ->required()
      ->expected(2, -1);
  app.add_option("--realism", realism_args,
                 "NAME=DIR: the folder whose realism.csv scored protocol NAME's traffic");
  app.add_option("--bootstrap", resamples, "bootstrap resamples of the rank agreement")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    std::map<std::string, std::string> realism_of;
    for (const std::string& argument : realism_args) {
      const auto [name, dir] = Split(argument, "--realism");
      realism_of[name] = dir;
    }
    std::vector<merge::ProtocolInput> protocols;
    for (const std::string& argument : protocol_args) {
      const auto [name, dir] = Split(argument, "protocol");
      merge::ProtocolInput protocol;
      protocol.name = name;
      const std::filesystem::path runs_csv = std::filesystem::path(dir) / "runs.csv";
      if (!std::filesystem::exists(runs_csv)) {
        throw std::runtime_error(
            fmt::format("{}: no such file (protocol {})", runs_csv.string(), name));
      }
      protocol.runs = merge::ReadRunsCsv(runs_csv);
      if (protocol.runs.Column("traffic") >= 0 && !protocol.runs.rows.empty()) {
        protocol.traffic = protocol.runs.Text(0, "traffic");
      }
      const auto realism = realism_of.find(name);
      if (realism != realism_of.end()) {
        protocol.realism_meta =
            merge::ReadRealismMeta(std::filesystem::path(realism->second) / "realism.csv");
        realism_of.erase(realism);
      }
      protocols.push_back(std::move(protocol));
    }
    if (!realism_of.empty()) {
      throw std::invalid_argument(
          fmt::format("--realism {}=...: no protocol of that name", realism_of.begin()->first));
    }
    merge::VerdictOptions options;
    options.bootstrap_resamples = resamples;
    const merge::ProtocolVerdict verdict = merge::JudgeProtocols(protocols, options);
    merge::WriteVerdict(verdict, out_dir);
    std::cout << (std::filesystem::path(out_dir) / "verdict.md").string() << "\n";
    if (!verdict.headline.empty()) {
      // The headline protocol's folder carries the verdict: its report opens with it.
      for (std::size_t i = 0; i < protocols.size(); ++i) {
        if (protocols[i].name != verdict.headline) continue;
        const std::filesystem::path folder = Split(protocol_args[i], "protocol").second;
        if (std::filesystem::equivalent(folder, out_dir)) continue;
        merge::WriteVerdict(verdict, folder);
        std::cout << (folder / "verdict.md").string() << "\n";
      }
      std::cout << "headline protocol: " << verdict.headline << " (" << verdict.headline_reason
                << ")\n";
    }
  } catch (const std::exception& error) {
    std::cerr << "compare_protocols: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
