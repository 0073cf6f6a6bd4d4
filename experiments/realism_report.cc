#include "experiments/realism_report.h"

#include <fmt/format.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

#include "experiments/runner.h"
#include "experiments/runs_table.h"
#include "metrics/realism.h"
#include "utilities/file_io.h"

namespace merge {
namespace {

// A trace CSV as rows of named columns.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int Column(const std::string& name, const std::filesystem::path& file) const {
    for (std::size_t c = 0; c < header.size(); ++c) {
      if (header[c] == name) return static_cast<int>(c);
    }
    throw std::runtime_error(file.string() + ": no column '" + name + "'");
  }
};

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  return fields;
}

Csv ReadCsv(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open the trace");
  Csv csv;
  std::string line;
  if (std::getline(in, line)) csv.header = Split(line);
  while (std::getline(in, line)) {
    if (!line.empty()) csv.rows.push_back(Split(line));
  }
  return csv;
}

int FrameOf(const std::string& t, double dt) {
  return static_cast<int>(std::lround(std::stod(t) / dt));
}

// The other vehicles of an others-trace, frame by frame.
TrafficFrames ReadOthers(const std::filesystem::path& file, double dt, int frames) {
  const Csv csv = ReadCsv(file);
  const int t = csv.Column("t", file), id = csv.Column("track_id", file);
  const int x = csv.Column("x", file), y = csv.Column("y", file);
  const int heading = csv.Column("heading", file), length = csv.Column("length", file);
  const int width = csv.Column("width", file), lane = csv.Column("lane", file);
  const int p = csv.Column("p", file);
  TrafficFrames out(static_cast<std::size_t>(frames));
  for (const std::vector<std::string>& row : csv.rows) {
    const int k = FrameOf(row[t], dt);
    if (k < 0 || k >= frames) continue;
    AgentSample a;
    a.track_id = std::stoi(row[id]);
    a.x = std::stod(row[x]);
    a.y = std::stod(row[y]);
    a.heading = std::stod(row[heading]);
    a.length = std::stod(row[length]);
    a.width = std::stod(row[width]);
    a.lane = std::stoi(row[lane]);
    a.p = std::stod(row[p]);
    out[k].push_back(a);
  }
  return out;
}

// Adds the ego of an ego trace (or recorded_ego.csv) to the frames, as an obstacle: no lane, so
// that the log and the rollouts count it alike.
void AddEgo(const std::filesystem::path& file, double dt, TrafficFrames* frames) {
  const Csv csv = ReadCsv(file);
  const int t = csv.Column("t", file), x = csv.Column("x", file), y = csv.Column("y", file);
  const int heading = csv.Column("heading", file), length = csv.Column("length", file);
  const int width = csv.Column("width", file);
  for (const std::vector<std::string>& row : csv.rows) {
    const int k = FrameOf(row[t], dt);
    if (k < 0 || k >= static_cast<int>(frames->size())) continue;
    AgentSample ego;
    ego.track_id = kRealismEgo;
    ego.x = std::stod(row[x]);
    ego.y = std::stod(row[y]);
    ego.heading = std::stod(row[heading]);
    ego.length = std::stod(row[length]);
    ego.width = std::stod(row[width]);
    (*frames)[k].insert((*frames)[k].begin(), ego);  // sorted: the ego's id is the smallest
  }
}

std::string F3(double value) { return fmt::format("{:.3f}", value); }

}  // namespace

void WriteRealism(const std::vector<std::shared_ptr<const LoadedScenario>>& scenarios,
                  const std::filesystem::path& out_dir) {
  const std::filesystem::path traces = out_dir / "traces";
  if (!std::filesystem::is_directory(traces)) {
    throw std::runtime_error(fmt::format(
        "{}: realism needs the runs' traces, and the folder has none (set write_traces: true)",
        out_dir.string()));
  }
  const RunsTable runs = ReadRunsCsv(out_dir / "runs.csv");
  // Variants in order of appearance, with their traffic.
  std::vector<std::string> variants;
  std::map<std::string, std::string> traffic_of;
  for (std::size_t r = 0; r < runs.rows.size(); ++r) {
    const std::string& variant = runs.Text(r, "variant");
    if (traffic_of.emplace(variant, runs.Text(r, "traffic")).second) variants.push_back(variant);
  }
  struct Row {
    std::string name, traffic;
    RealismScore score;
  };
  RealismAccumulator reference;
  std::map<std::string, RealismAccumulator> by_variant;
  for (const auto& scenario : scenarios) {
    const std::string& name = scenario->spec().name;
    const std::filesystem::path dir = traces / name;
    if (!std::filesystem::exists(dir / "others.csv")) {
      throw std::runtime_error(fmt::format(
          "{}: no recorded traffic trace for realism (set write_traces: true)", dir.string()));
    }
    const double dt = scenario->frame_period();
    const int frames = static_cast<int>(scenario->replay().size());
    const TrafficFrames recorded = ReadOthers(dir / "others.csv", dt, frames);
    TrafficFrames log = recorded;
    if (std::filesystem::exists(dir / "recorded_ego.csv")) {
      AddEgo(dir / "recorded_ego.csv", dt, &log);
    }
    reference.Add(RealismScenario{&scenario->road(), dt, log, {log}});
    std::map<std::string, RealismScenario> of_variant;
    for (std::size_t r = 0; r < runs.rows.size(); ++r) {
      if (runs.Text(r, "scenario") != name) continue;
      const std::string& variant = runs.Text(r, "variant");
      const std::string stem =
          fmt::format("{}_run{:03d}", TraceStem(variant), std::stoi(runs.Text(r, "run")));
      auto [it, fresh] = of_variant.try_emplace(variant);
      if (fresh) it->second = RealismScenario{&scenario->road(), dt, log, {}};
      TrafficFrames rollout = std::filesystem::exists(dir / (stem + "_others.csv"))
                                  ? ReadOthers(dir / (stem + "_others.csv"), dt, frames)
                                  : recorded;  // a replay run's traffic is the recording
      if (std::filesystem::exists(dir / (stem + ".csv"))) {
        AddEgo(dir / (stem + ".csv"), dt, &rollout);
      }
      it->second.rollouts.push_back(std::move(rollout));
    }
    for (const auto& [variant, realism] : of_variant) by_variant[variant].Add(realism);
  }
  std::vector<Row> rows;
  rows.push_back(Row{"recorded log (reference)", "log", reference.Score()});
  for (const std::string& variant : variants) {
    rows.push_back(Row{variant, traffic_of[variant], by_variant[variant].Score()});
  }

  std::string csv = "variant,traffic,scenarios,rollouts,vehicles";
  for (int f = 0; f < kNumRealismFeatures; ++f) csv += fmt::format(",{}", RealismFeatureName(f));
  csv += ",kinematic,interactive,map,meta\n";
  std::string md =
      "# Realism of the traffic (WOSAC-style likelihood of the record under the rollouts)\n\n"
      "Per recorded vehicle, the likelihood of its recorded speed, acceleration, angular speed "
      "and acceleration, distance to the nearest vehicle, time to collision and distance to the "
      "road's edge under the histogram of its rollouts' values, and of its recorded collision "
      "and off-road outcome; meta = WOSAC 2023's weighted sum (kinematic 0.20, interactive "
      "0.45, map 0.35). The recorded log scored against itself is the reference: no traffic can "
      "be more like the record.\n\n"
      "| variant | traffic | rollouts | vehicles | kinematic | interactive | map | meta |\n"
      "|---|---|---|---|---|---|---|---|\n";
  for (const Row& row : rows) {
    const RealismScore& s = row.score;
    csv +=
        fmt::format("{},{},{},{},{}", row.name, row.traffic, s.scenarios, s.rollouts, s.vehicles);
    for (int f = 0; f < kNumRealismFeatures; ++f) csv += fmt::format(",{}", F3(s.feature[f]));
    csv += fmt::format(",{},{},{},{}\n", F3(s.kinematic), F3(s.interactive), F3(s.map), F3(s.meta));
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | **{}** |\n", row.name, row.traffic,
                      s.rollouts, s.vehicles, F3(s.kinematic), F3(s.interactive), F3(s.map),
                      F3(s.meta));
  }
  WriteFileAtomically(out_dir / "realism.csv", csv);
  WriteFileAtomically(out_dir / "realism.md", md);
}

}  // namespace merge
