#include "experiments/experiment_config.h"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "experiments/experiment_config_parts.h"
#include "planners/registry.h"
#include "scenarios/suite/suite.h"

namespace merge {
namespace {

using config_internal::FindSetting;
using config_internal::SelectScenarios;
using config_internal::SettingNames;
using config_internal::SplitPath;

struct NoiseFields {
  ObservationNoise* noise;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("position_variance", &noise->position_variance, yaml::NonNegative());
    a->Visit("velocity_variance", &noise->velocity_variance, yaml::NonNegative());
    a->Visit("heading_variance", &noise->heading_variance, yaml::NonNegative());
  }
};

struct LimitsFields {
  VehicleLimits* limits;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("a_min_mps2", &limits->a_min, yaml::InRange{-20.0, 0.0});
    a->Visit("a_max_mps2", &limits->a_max, yaml::InRange{0.0, 20.0});
    a->VisitDegrees("dtheta_max_deg", &limits->dtheta_max, yaml::InRange{0.0, 45.0});
  }
};

struct PlannerFields {
  PlannerEntry entry;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("name", &entry.name, yaml::Required(), yaml::NonEmpty());
    a->Visit("label", &entry.label, yaml::NonEmpty());
    a->Visit("type", &entry.type, yaml::Required(), yaml::NonEmpty());
    a->Visit("control_period_s", &entry.control_period, yaml::Positive(), yaml::Finite());
    a->Visit("budget_ms", &entry.budget_ms, yaml::Positive(), yaml::Finite());
    a->Visit("params", &entry.params);
  }
};

struct TablesFields {
  std::optional<std::vector<std::string>> columns;
  std::optional<bool> ci;
  yaml::RawNode labels;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("columns", &columns, yaml::NonEmpty());
    a->Visit("ci", &ci);
    a->Visit("labels", &labels);
  }
};

struct SweepParameterFields {
  std::optional<std::string> planner;
  std::string param;
  std::string setting;
  yaml::RawNode values;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("planner", &planner, yaml::NonEmpty());
    a->Visit("param", &param);
    a->Visit("setting", &setting);
    a->Visit("values", &values, yaml::Required());
  }
};

struct SweepFields {
  SweepMode mode = SweepMode::kOneAtATime;
  bool include_base = true;
  std::vector<SweepParameterFields> parameters;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->VisitEnum("mode", &mode,
                 {{"grid", SweepMode::kGrid}, {"one_at_a_time", SweepMode::kOneAtATime}});
    a->Visit("include_base", &include_base);
    a->Visit("parameters", &parameters, yaml::Required(), yaml::NonEmpty());
  }
};

// A `scenarios` entry that selects rows of a scenario index.
// The `suite` section: a generated scenario suite the scenarios come from (built on first use).
struct SuiteFields {
  std::filesystem::path cache;
  std::filesystem::path manifest;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("cache", &cache, yaml::Required(), yaml::NonEmpty());
    a->Visit("manifest", &manifest, yaml::Required(), yaml::NonEmpty());
  }
};

struct ConfigFields {
  ExperimentConfig* config;
  std::optional<SuiteFields> suite{};
  NoiseFields noise{&config->simulation.noise};
  LimitsFields limits{&config->simulation.limits};
  std::vector<yaml::RawNode> scenarios{};  // a path, a glob or an IndexSelectionFields each
  std::vector<PlannerFields> planners{};
  SweepFields sweep{};
  std::optional<TablesFields> tables{};

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("name", &config->name, yaml::Required(), yaml::NonEmpty());
    a->Visit("seed", &config->seed);
    a->Visit("runs", &config->runs, yaml::Positive());
    a->Visit("control_period_s", &config->control_period, yaml::Positive(), yaml::Finite());
    a->Visit("sensing_range_m", &config->simulation.sensing_range, yaml::Positive());
    a->Visit("v_des_mps", &config->simulation.v_des, yaml::Positive(), yaml::Finite());
    a->Visit("observation_noise", &noise);
    a->Visit("vehicle_limits", &limits);
    a->Visit("write_traces", &config->write_traces);
    a->Visit("realism", &config->realism);
    a->Visit("lane_end_guard", &config->simulation.lane_end_guard);
    a->Visit("traffic", &config->simulation.traffic);
    a->Visit("reference", &config->reference);
    a->Visit("scenarios", &scenarios, yaml::Required(), yaml::NonEmpty());
    a->Visit("planners", &planners, yaml::Required(), yaml::NonEmpty());
    a->Visit("sweep", &sweep);
    a->Visit("tables", &tables);
    a->Visit("suite", &suite);
  }
};

// The `tables` section: known columns, labels naming a scenario or a planner variant.
void ReadTables(const TablesFields& fields, const std::filesystem::path& file,
                const yaml::YamlLocations& locations, ExperimentConfig* config) {
  config->tables_given = true;
  if (fields.columns) {
    for (std::size_t i = 0; i < fields.columns->size(); ++i) {
      const std::string& name = (*fields.columns)[i];
      if (!IsPaperColumn(name)) {
        locations.Fail(fmt::format("tables.columns[{}]", i),
                       "a paper table column (" + PaperColumnList() + ")", "'" + name + "'");
      }
    }
    config->tables.columns = *fields.columns;
  }
  if (fields.ci) config->tables.ci = *fields.ci;
  if (!fields.labels.present()) return;
  if (!fields.labels.node.IsMap()) {
    locations.Fail("tables.labels", "a mapping of scenario or planner names to labels",
                   yaml::internal::Describe(fields.labels.node));
  }
  std::set<std::string> ids;
  for (const ScenarioSpec& s : config->scenarios) ids.insert(s.name);
  for (const PlannerVariant& v : config->variants) ids.insert(v.name);
  for (const PlannerEntry& e : config->planners) ids.insert(e.name);
  for (const auto& item : fields.labels.node) {
    const int line = item.first.Mark().is_null() ? fields.labels.line : item.first.Mark().line + 1;
    const std::string id = item.first.IsScalar() ? item.first.Scalar() : "";
    const std::string key = "tables.labels." + id;
    if (ids.count(id) == 0) {
      throw yaml::YamlError(file.string(), line, key,
                            "the name of a scenario or planner of this config", "'" + id + "'");
    }
    if (!item.second.IsScalar() || item.second.Scalar().empty()) {
      throw yaml::YamlError(file.string(), line, key, "a non-empty label",
                            yaml::internal::Describe(item.second));
    }
    config->tables.labels[id] = item.second.Scalar();
  }
}

ExperimentConfig LoadExperimentDocument(const YAML::Node& document,
                                        const std::filesystem::path& file) {
  ExperimentConfig config;
  config.file = file;
  ConfigFields fields{&config};
  yaml::YamlLocations locations(file.string());
  yaml::LoadYamlNode(document, "", &locations, &fields);
  if (config.realism && !config.write_traces) {
    locations.Fail("realism", "write_traces: true (realism scores the runs' traces)",
                   "realism: true with write_traces: false");
  }

  if (fields.suite) {
    // The suite's files are made by the first command that needs them (scenarios/suite).
    const std::filesystem::path base = file.parent_path();
    const std::filesystem::path cache =
        fields.suite->cache.is_relative() ? base / fields.suite->cache : fields.suite->cache;
    const std::filesystem::path manifest =
        fields.suite->manifest.is_relative() ? base / fields.suite->manifest
                                             : fields.suite->manifest;
    if (!std::filesystem::exists(manifest)) {
      locations.Fail("suite.manifest", "an existing manifest file",
                     "'" + manifest.string() + "' (not found)");
    }
    suite::SuiteParams params;
    params.progress = [](const std::string& line) { fmt::print(stderr, "{}\n", line); };
    try {
      suite::EnsureSuite(cache.lexically_normal(), manifest, params);
    } catch (const std::exception& e) {
      locations.Fail("suite", "a suite cache that builds and matches its manifest", e.what());
    }
  }
  SelectScenarios(fields.scenarios, file.parent_path(), &locations, &config);
  std::set<std::string> planner_names;
  for (std::size_t i = 0; i < fields.planners.size(); ++i) {
    PlannerEntry& entry = fields.planners[i].entry;
    const std::string key = fmt::format("planners[{}]", i);
    if (!planner_names.insert(entry.name).second) {
      locations.Fail(key + ".name", "a unique planner name", "'" + entry.name + "' again");
    }
    if (entry.name.find_first_of("[],\"\n") != std::string::npos) {
      locations.Fail(key + ".name", "a name without [ ] , \" or newlines", "'" + entry.name + "'");
    }
    if (entry.type == kHumanPlannerType) {
      if (entry.params.present()) {
        locations.Fail(key + ".params", "no params for the human reference", "a params mapping");
      }
    } else {
      bool known = false;
      for (const PlannerRegistration& registration : RegisteredPlanners()) {
        known = known || registration.type == entry.type;
      }
      if (!known) {
        locations.Fail(key + ".type",
                       "a planner type (" + RegisteredPlannerTypes() + ") or human",
                       "'" + entry.type + "'");
      }
      CreatePlanner(entry.type, entry.params);  // validates the params strictly
    }
    config.planners.push_back(std::move(entry));
  }

  // The sweep section: each parameter names a params path of one planner or a setting.
  config.sweep.mode = fields.sweep.mode;
  config.sweep.include_base = fields.sweep.include_base;
  for (std::size_t i = 0; i < fields.sweep.parameters.size(); ++i) {
    SweepParameterFields& f = fields.sweep.parameters[i];
    const std::string key = fmt::format("sweep.parameters[{}]", i);
    SweepParameter p;
    p.planner = f.planner;
    p.param = f.param;
    p.setting = f.setting;
    if (p.param.empty() == p.setting.empty()) {
      locations.Fail(key + (p.param.empty() ? ".values" : ".setting"),
                     "exactly one of 'param' (a planner params path) and 'setting'",
                     p.param.empty() ? "neither" : "both");
    }
    if (p.planner) {
      const PlannerEntry* entry = nullptr;
      for (const PlannerEntry& e : config.planners) {
        if (e.name == *p.planner) entry = &e;
      }
      if (entry == nullptr) {
        std::string valid;
        for (const PlannerEntry& e : config.planners) valid += (valid.empty() ? "" : ", ") + e.name;
        locations.Fail(key + ".planner", "a planner name of this config (" + valid + ")",
                       "'" + *p.planner + "'");
      }
      if (entry->type == kHumanPlannerType) {
        locations.Fail(key + ".planner", "a planner that plans (human replays a recording)",
                       "'" + *p.planner + "'");
      }
    }
    if (!p.param.empty()) {
      if (!p.planner)
        locations.Fail(key + ".param", "a 'planner' naming whose param this is", "none");
      for (const std::string& part : SplitPath(p.param)) {
        if (part.empty())
          locations.Fail(key + ".param", "a dotted params path", "'" + p.param + "'");
      }
    } else if (FindSetting(p.setting) == nullptr) {
      locations.Fail(key + ".setting", "a sweepable setting (" + SettingNames() + ")",
                     "'" + p.setting + "'");
    }
    if (!f.values.node.IsSequence() || f.values.node.size() == 0) {
      locations.Fail(key + ".values", "a non-empty sequence of values",
                     yaml::internal::Describe(f.values.node));
    }
    for (std::size_t v = 0; v < f.values.node.size(); ++v) {
      const YAML::Node value = f.values.node[v];
      const int line = value.Mark().is_null() ? f.values.line : value.Mark().line + 1;
      if (!value.IsScalar()) {
        throw yaml::YamlError(file.string(), line, fmt::format("{}.values[{}]", key, v),
                              "a scalar value", yaml::internal::Describe(value));
      }
      p.values.push_back(value);
      p.value_lines.push_back(line);
    }
    config.sweep.parameters.push_back(std::move(p));
  }
  config.variants = ExpandVariants(config);

  if (!config.reference.empty()) {
    bool found = false;
    for (const PlannerVariant& v : config.variants) found = found || v.name == config.reference;
    if (!found) {
      std::string valid;
      for (const PlannerVariant& v : config.variants) valid += (valid.empty() ? "" : ", ") + v.name;
      locations.Fail("reference", "the name of a planner variant that runs (" + valid + ")",
                     "'" + config.reference + "'");
    }
  }
  if (fields.tables) ReadTables(*fields.tables, file, locations, &config);
  return config;
}

}  // namespace

ExperimentConfig LoadExperimentConfig(const std::filesystem::path& file) {
  return LoadExperimentDocument(yaml::ParseYamlFile(file), file);
}

ExperimentConfig ParseExperimentConfig(const std::string& yaml_text,
                                       const std::filesystem::path& source_file) {
  return LoadExperimentDocument(yaml::ParseYamlString(yaml_text, source_file.string()),
                                source_file);
}

PaperTableOptions ExperimentConfig::PaperTables() const {
  PaperTableOptions options = tables;
  for (const PlannerEntry& entry : planners) {
    if (!entry.label.empty() && options.labels.count(entry.name) == 0) {
      options.labels[entry.name] = entry.label;
    }
  }
  return options;
}

}  // namespace merge
