// The effective experiment config as YAML (the manifest) and its hash (resume's guard), from the
// loaded config (experiment_config.h).
#include "experiments/experiment_config.h"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "utilities/seeds.h"

namespace merge {
namespace {

void EmitSettings(YAML::Emitter& out, const SimulationSettings& s) {
  out << YAML::Key << "sensing_range_m" << YAML::Value << yaml::FormatDouble(s.sensing_range);
  out << YAML::Key << "v_des_mps" << YAML::Value << yaml::FormatDouble(s.v_des);
  out << YAML::Key << "observation_noise" << YAML::Value << YAML::BeginMap << YAML::Key
      << "position_variance" << YAML::Value << yaml::FormatDouble(s.noise.position_variance)
      << YAML::Key << "velocity_variance" << YAML::Value
      << yaml::FormatDouble(s.noise.velocity_variance) << YAML::Key << "heading_variance"
      << YAML::Value << yaml::FormatDouble(s.noise.heading_variance) << YAML::EndMap;
  out << YAML::Key << "vehicle_limits" << YAML::Value << YAML::BeginMap << YAML::Key << "a_min_mps2"
      << YAML::Value << yaml::FormatDouble(s.limits.a_min) << YAML::Key << "a_max_mps2"
      << YAML::Value << yaml::FormatDouble(s.limits.a_max) << YAML::Key << "dtheta_max_deg"
      << YAML::Value << yaml::FormatDegrees(s.limits.dtheta_max) << YAML::EndMap;
  out << YAML::Key << "lane_end_guard" << YAML::Value << s.lane_end_guard;
  out << YAML::Key << "traffic" << YAML::Value << YAML::Load(yaml::SaveYamlString(s.traffic));
}

void EmitVariant(YAML::Emitter& out, const PlannerVariant& v) {
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << v.name;
  out << YAML::Key << "planner" << YAML::Value << v.entry.name;
  out << YAML::Key << "type" << YAML::Value << v.entry.type;
  if (!v.is_human()) {
    out << YAML::Key << "control_period_s" << YAML::Value << yaml::FormatDouble(v.control_period);
    out << YAML::Key << "budget_ms" << YAML::Value << yaml::FormatDouble(v.budget_ms);
  }
  out << YAML::Key << "swept" << YAML::Value << YAML::Flow << YAML::BeginMap;
  for (const auto& [key, value] : v.assignments) out << YAML::Key << key << YAML::Value << value;
  out << YAML::EndMap;
  if (v.entry.params.present()) out << YAML::Key << "params" << YAML::Value << v.entry.params.node;
  if (!v.is_human()) {
    out << YAML::Key << "settings" << YAML::Value << YAML::BeginMap;
    EmitSettings(out, v.simulation);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
}

std::string FileText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

std::string ExperimentConfigToYaml(const ExperimentConfig& config) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "file" << YAML::Value << config.file.string();
  out << YAML::Key << "name" << YAML::Value << config.name;
  out << YAML::Key << "seed" << YAML::Value << config.seed;
  out << YAML::Key << "runs" << YAML::Value << config.runs;
  out << YAML::Key << "control_period_s" << YAML::Value
      << yaml::FormatDouble(config.control_period);
  EmitSettings(out, config.simulation);
  out << YAML::Key << "write_traces" << YAML::Value << config.write_traces;
  out << YAML::Key << "realism" << YAML::Value << config.realism;
  out << YAML::Key << "reference" << YAML::Value << config.ReferenceVariant();
  out << YAML::Key << "scenarios" << YAML::Value << YAML::BeginSeq;
  for (const auto& path : config.scenario_files) out << path.string();
  out << YAML::EndSeq;
  // How the list was selected, when not by plain paths alone (so a config of plain paths writes
  // the same manifest as before globs and indexes existed).
  const bool selected =
      std::any_of(config.scenario_sources.begin(), config.scenario_sources.end(),
                  [](const ScenarioSource& s) { return s.kind != ScenarioSource::Kind::kPath; });
  if (selected) {
    out << YAML::Key << "scenario_selection" << YAML::Value << YAML::BeginSeq;
    for (const ScenarioSource& source : config.scenario_sources) {
      out << YAML::Flow << YAML::BeginMap;
      switch (source.kind) {
        case ScenarioSource::Kind::kPath:
          out << YAML::Key << "path" << YAML::Value << source.text;
          break;
        case ScenarioSource::Kind::kGlob:
          out << YAML::Key << "glob" << YAML::Value << source.text;
          break;
        case ScenarioSource::Kind::kIndex:
          out << YAML::Key << "index" << YAML::Value << source.text;
          if (!source.where.empty()) out << YAML::Key << "where" << YAML::Value << source.where;
          if (source.limit) out << YAML::Key << "limit" << YAML::Value << *source.limit;
          break;
      }
      out << YAML::Key << "scenarios" << YAML::Value << source.count << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  out << YAML::Key << "planners" << YAML::Value << YAML::BeginSeq;
  for (const PlannerEntry& entry : config.planners) {
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << entry.name;
    if (!entry.label.empty()) out << YAML::Key << "label" << YAML::Value << entry.label;
    out << YAML::Key << "type" << YAML::Value << entry.type;
    out << YAML::Key << "control_period_s" << YAML::Value
        << yaml::FormatDouble(config.ControlPeriodOf(entry));
    if (entry.budget_ms)
      out << YAML::Key << "budget_ms" << YAML::Value << yaml::FormatDouble(*entry.budget_ms);
    if (entry.params.present()) out << YAML::Key << "params" << YAML::Value << entry.params.node;
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  if (config.sweep.present()) {
    out << YAML::Key << "sweep" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "mode" << YAML::Value
        << (config.sweep.mode == SweepMode::kGrid ? "grid" : "one_at_a_time");
    out << YAML::Key << "include_base" << YAML::Value << config.sweep.include_base;
    out << YAML::Key << "parameters" << YAML::Value << YAML::BeginSeq;
    for (const SweepParameter& p : config.sweep.parameters) {
      out << YAML::Flow << YAML::BeginMap;
      if (p.planner) out << YAML::Key << "planner" << YAML::Value << *p.planner;
      out << YAML::Key << (p.param.empty() ? "setting" : "param") << YAML::Value << p.key();
      out << YAML::Key << "values" << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (const YAML::Node& value : p.values) out << value;
      out << YAML::EndSeq << YAML::EndMap;
    }
    out << YAML::EndSeq << YAML::EndMap;
  }
  out << YAML::Key << "variants" << YAML::Value << YAML::BeginSeq;
  for (const PlannerVariant& v : config.variants) EmitVariant(out, v);
  out << YAML::EndSeq;
  // The paper tables' settings (not part of the config hash: they change no result), written
  // only when the config has a tables section or labels, so make_tables can re-make them.
  const PaperTableOptions paper = config.PaperTables();
  if (config.tables_given || !paper.labels.empty()) {
    out << YAML::Key << "tables" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "columns" << YAML::Value << YAML::Flow << paper.columns;
    out << YAML::Key << "ci" << YAML::Value << paper.ci;
    out << YAML::Key << "labels" << YAML::Value << YAML::BeginMap;
    for (const auto& [id, label] : paper.labels) out << YAML::Key << id << YAML::Value << label;
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndMap;
  return out.c_str();
}

std::string ConfigHash(const ExperimentConfig& config, int runs, std::uint64_t seed) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << config.name;
  out << YAML::Key << "seed" << YAML::Value << seed;
  out << YAML::Key << "runs" << YAML::Value << runs;
  out << YAML::Key << "write_traces" << YAML::Value << config.write_traces;
  out << YAML::Key << "settings" << YAML::Value << YAML::BeginMap;
  EmitSettings(out, config.simulation);
  out << YAML::EndMap;
  out << YAML::Key << "scenarios" << YAML::Value << YAML::BeginSeq;
  for (std::size_t i = 0; i < config.scenarios.size(); ++i) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value
        << config.scenarios[i].name << YAML::Key << "content" << YAML::Value
        << fmt::format("{:016x}", StableHash(FileText(config.scenario_files[i]))) << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "variants" << YAML::Value << YAML::BeginSeq;
  for (const PlannerVariant& v : config.variants) EmitVariant(out, v);
  out << YAML::EndSeq << YAML::EndMap;
  return fmt::format("{:016x}", StableHash(out.c_str()));
}

}  // namespace merge
