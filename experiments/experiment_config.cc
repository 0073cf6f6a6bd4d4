#include "experiments/experiment_config.h"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "planners/registry.h"
#include "scenarios/mining/scenario_index.h"
#include "scenarios/suite/suite.h"
#include "utilities/seeds.h"

namespace merge {
namespace {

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
struct IndexSelectionFields {
  std::filesystem::path index;
  std::optional<std::string> where;
  std::optional<int> limit;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("index", &index, yaml::Required(), yaml::NonEmpty());
    a->Visit("where", &where);
    a->Visit("limit", &limit, yaml::Positive());
  }
};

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

// ---- Sweepable settings -------------------------------------------------------------------------

struct SettingSpec {
  const char* name;
  double lo, hi;     // accepted closed range (of the value as written, e.g. degrees)
  bool exclusive_lo; // lo itself is not accepted (a period or budget of 0)
  const char* expected;
};

const std::vector<SettingSpec>& Settings() {
  static const std::vector<SettingSpec> kSettings = {
      {"control_period_s", 0.0, 1e9, true, "a positive number"},
      {"budget_ms", 0.0, 1e12, true, "a positive number"},
      {"sensing_range_m", 0.0, 1e9, true, "a positive number"},
      {"observation_noise.position_variance", 0.0, 1e9, false, "a non-negative number"},
      {"observation_noise.velocity_variance", 0.0, 1e9, false, "a non-negative number"},
      {"observation_noise.heading_variance", 0.0, 1e9, false, "a non-negative number"},
      {"vehicle_limits.a_min_mps2", -20.0, 0.0, false, "a number in [-20, 0]"},
      {"vehicle_limits.a_max_mps2", 0.0, 20.0, false, "a number in [0, 20]"},
      {"vehicle_limits.dtheta_max_deg", 0.0, 45.0, false, "a number in [0, 45]"},
  };
  return kSettings;
}

const SettingSpec* FindSetting(const std::string& name) {
  for (const SettingSpec& spec : Settings()) {
    if (name == spec.name) return &spec;
  }
  return nullptr;
}

std::string SettingNames() {
  std::string names;
  for (const SettingSpec& spec : Settings())
    names += (names.empty() ? "" : ", ") + std::string(spec.name);
  return names;
}

// A setting's value was range-checked at load; this applies it to the variant.
void ApplySetting(const std::string& name, double value, PlannerVariant* variant,
                  std::optional<double>* budget_override) {
  SimulationSettings& s = variant->simulation;
  if (name == "control_period_s") {
    variant->control_period = value;
    variant->entry.control_period = value;
  } else if (name == "budget_ms") {
    *budget_override = value;
  } else if (name == "sensing_range_m") {
    s.sensing_range = value;
  } else if (name == "observation_noise.position_variance") {
    s.noise.position_variance = value;
  } else if (name == "observation_noise.velocity_variance") {
    s.noise.velocity_variance = value;
  } else if (name == "observation_noise.heading_variance") {
    s.noise.heading_variance = value;
  } else if (name == "vehicle_limits.a_min_mps2") {
    s.limits.a_min = value;
  } else if (name == "vehicle_limits.a_max_mps2") {
    s.limits.a_max = value;
  } else if (name == "vehicle_limits.dtheta_max_deg") {
    s.limits.dtheta_max = yaml::DegreesToRadians(value);
  } else {
    throw std::logic_error("ApplySetting: unknown setting " + name);
  }
}

// The text of a swept value in a variant name: numbers in shortest round-trip form (so 1e2 and
// 100 name the same variant), anything else verbatim.
std::string ValueText(const YAML::Node& value) {
  if (!yaml::internal::IsQuoted(value)) {
    if (const std::optional<double> number = yaml::internal::ParseDouble(value.Scalar())) {
      return yaml::FormatDouble(*number);
    }
  }
  return value.Scalar();
}

std::vector<std::string> SplitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::string part;
  for (const char c : path) {
    if (c == '.') {
      parts.push_back(part);
      part.clear();
    } else {
      part += c;
    }
  }
  parts.push_back(part);
  return parts;
}

// Sets `path` (dotted) in the mapping `root` to `value`, creating mappings on the way. Returns
// false (and names the offending component in *what) if a component on the way is not a mapping.
bool SetPath(YAML::Node root, const std::string& path, const YAML::Node& value, std::string* what) {
  const std::vector<std::string> parts = SplitPath(path);
  YAML::Node current;
  current.reset(root);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node child = current[parts[i]];
    if (!child.IsDefined() || child.IsNull()) {
      current[parts[i]] = YAML::Node(YAML::NodeType::Map);
      child.reset(current[parts[i]]);
    } else if (!child.IsMap()) {
      *what = "'" + parts[i] + "' is not a mapping in the planner's params";
      return false;
    }
    current.reset(child);
  }
  current[parts.back()] = value;
  return true;
}

// The value of a swept setting: a plain number in the setting's range.
double SettingValue(const SettingSpec& spec, const YAML::Node& node, const std::string& file,
                    int line, const std::string& key) {
  std::optional<double> value;
  if (node.IsScalar() && !yaml::internal::IsQuoted(node))
    value = yaml::internal::ParseDouble(node.Scalar());
  const bool ok = value && std::isfinite(*value) && *value >= spec.lo && *value <= spec.hi &&
                  !(spec.exclusive_lo && *value <= spec.lo);
  if (!ok) throw yaml::YamlError(file, line, key, spec.expected, yaml::internal::Describe(node));
  return *value;
}

struct Assignment {
  std::size_t parameter;  // index into sweep.parameters
  std::size_t value;      // index into its values
};

PlannerVariant BaseVariant(const ExperimentConfig& config, std::size_t index) {
  PlannerVariant variant;
  variant.entry_index = index;
  variant.entry = config.planners[index];
  variant.name = variant.entry.name;
  variant.simulation = config.simulation;
  variant.control_period = config.ControlPeriodOf(variant.entry);
  return variant;
}

// Applies `assignments` to the base variant of entry `index`. Throws YamlError if a planner's
// params path cannot be set.
PlannerVariant MakeVariant(const ExperimentConfig& config, std::size_t index,
                           const std::vector<Assignment>& assignments) {
  PlannerVariant variant = BaseVariant(config, index);
  std::optional<double> budget_override;
  if (!assignments.empty()) {
    YAML::Node params = variant.entry.params.present() ? YAML::Clone(variant.entry.params.node)
                                                       : YAML::Node(YAML::NodeType::Map);
    if (!params.IsMap()) {
      throw yaml::YamlError(config.file.string(), variant.entry.params.line,
                            variant.entry.params.path, "a mapping of params to sweep",
                            yaml::internal::Describe(params));
    }
    bool params_changed = false;
    std::string name;
    for (const Assignment& a : assignments) {
      const SweepParameter& p = config.sweep.parameters[a.parameter];
      const YAML::Node& value = p.values[a.value];
      const int line = p.value_lines[a.value];
      const std::string key = fmt::format("sweep.parameters[{}].values[{}]", a.parameter, a.value);
      if (!p.param.empty()) {
        std::string what;
        if (!SetPath(params, p.param, value, &what)) {
          throw yaml::YamlError(config.file.string(), line, key, "a settable params path", what);
        }
        params_changed = true;
      } else {
        const SettingSpec* spec = FindSetting(p.setting);
        ApplySetting(p.setting, SettingValue(*spec, value, config.file.string(), line, key),
                     &variant, &budget_override);
      }
      const std::string text = ValueText(value);
      variant.assignments.emplace_back(p.key(), text);
      // Appended piece by piece: `"," + std::string&&` (an insert at the front) trips GCC 12's
      // -Wrestrict false positive in Release builds.
      if (!name.empty()) name += ',';
      name += p.key();
      name += '=';
      name += text;
    }
    variant.name = variant.entry.name + "[" + name + "]";
    if (params_changed) {
      // reset(), not operator=: assigning a YAML::Node that refers to the base entry's params
      // would overwrite the base's content (yaml-cpp assigns through references).
      yaml::RawNode& raw = variant.entry.params;
      raw.node.reset(params);
      if (raw.file.empty()) raw.file = config.file.string();
      if (raw.path.empty()) raw.path = fmt::format("planners[{}].params", index);
    }
  }
  variant.simulation.control_period = variant.control_period;
  variant.budget_ms =
      budget_override.value_or(variant.entry.budget_ms.value_or(variant.control_period * 1000.0));
  return variant;
}

// Checks that the variant's planner accepts its params; rethrows a planner's complaint as an
// error at the sweep entry that caused it.
void ValidateVariant(const ExperimentConfig& config, const PlannerVariant& variant,
                     const std::vector<Assignment>& assignments) {
  if (variant.is_human()) return;
  try {
    CreatePlanner(variant.entry.type, variant.entry.params);
  } catch (const yaml::YamlError& error) {
    if (assignments.empty()) throw;
    const Assignment& a = assignments.front();
    const SweepParameter& p = config.sweep.parameters[a.parameter];
    throw yaml::YamlError(config.file.string(), p.value_lines[a.value],
                          fmt::format("sweep.parameters[{}].values[{}]", a.parameter, a.value),
                          fmt::format("values the planner '{}' accepts (variant {})",
                                      variant.entry.name, variant.name),
                          error.what());
  }
}

}  // namespace

std::string ExperimentConfig::ReferenceVariant() const {
  if (!reference.empty()) return reference;
  return variants.empty() ? std::string() : variants.front().name;
}

std::vector<PlannerVariant> ExpandVariants(const ExperimentConfig& config) {
  std::vector<PlannerVariant> variants;
  std::set<std::string> names;
  auto add = [&](PlannerVariant variant, const std::vector<Assignment>& assignments) {
    ValidateVariant(config, variant, assignments);
    if (!names.insert(variant.name).second) {
      const Assignment a = assignments.empty() ? Assignment{0, 0} : assignments.back();
      throw yaml::YamlError(
          config.file.string(),
          config.sweep.present() ? config.sweep.parameters[a.parameter].value_lines[a.value] : 0,
          "sweep", "distinct variant names", "'" + variant.name + "' twice");
    }
    variants.push_back(std::move(variant));
  };
  for (std::size_t index = 0; index < config.planners.size(); ++index) {
    const PlannerEntry& entry = config.planners[index];
    std::vector<std::size_t> relevant;
    for (std::size_t i = 0; i < config.sweep.parameters.size(); ++i) {
      const SweepParameter& p = config.sweep.parameters[i];
      const bool mine = p.planner && *p.planner == entry.name;
      if (!p.param.empty() ? mine : (entry.type != kHumanPlannerType && (!p.planner || mine))) {
        relevant.push_back(i);
      }
    }
    if (relevant.empty() || config.sweep.include_base) add(MakeVariant(config, index, {}), {});
    if (relevant.empty()) continue;
    // Every single value first (so a bad value is reported at its own line), as one_at_a_time.
    std::vector<PlannerVariant> singles;
    std::vector<std::vector<Assignment>> single_assignments;
    for (const std::size_t i : relevant) {
      for (std::size_t v = 0; v < config.sweep.parameters[i].values.size(); ++v) {
        single_assignments.push_back({{i, v}});
        singles.push_back(MakeVariant(config, index, single_assignments.back()));
        ValidateVariant(config, singles.back(), single_assignments.back());
      }
    }
    if (config.sweep.mode == SweepMode::kOneAtATime) {
      for (std::size_t k = 0; k < singles.size(); ++k)
        add(std::move(singles[k]), single_assignments[k]);
      continue;
    }
    // Grid: the cartesian product, the first parameter varying slowest. One too large to run is
    // a config error, not an endless expansion (10 values of 8 settings would be 10^8 variants).
    std::size_t grid_size = 1;
    for (const std::size_t i : relevant) {
      grid_size = std::min(kMaxVariants + 1, grid_size * config.sweep.parameters[i].values.size());
    }
    if (variants.size() + grid_size > kMaxVariants) {
      const SweepParameter& first = config.sweep.parameters[relevant.front()];
      throw yaml::YamlError(
          config.file.string(), first.value_lines.empty() ? 0 : first.value_lines.front(), "sweep",
          fmt::format("at most {} planner variants in all", kMaxVariants),
          fmt::format("{} grid variants of planner '{}' after {} others",
                      grid_size > kMaxVariants ? fmt::format("more than {}", kMaxVariants)
                                               : std::to_string(grid_size),
                      entry.name, variants.size()));
    }
    std::vector<std::size_t> odometer(relevant.size(), 0);
    bool done = false;
    while (!done) {
      std::vector<Assignment> assignments;
      for (std::size_t k = 0; k < relevant.size(); ++k)
        assignments.push_back({relevant[k], odometer[k]});
      add(MakeVariant(config, index, assignments), assignments);
      std::size_t k = relevant.size();
      while (true) {
        if (k == 0) {
          done = true;
          break;
        }
        --k;
        if (++odometer[k] < config.sweep.parameters[relevant[k]].values.size()) break;
        odometer[k] = 0;
      }
    }
  }
  return variants;
}

namespace {

// ---- Scenario selection -------------------------------------------------------------------------

bool IsGlob(const std::string& text) { return text.find_first_of("*?[") != std::string::npos; }

// `text` with glob(3)'s special characters escaped, so it matches itself only.
std::string EscapeGlob(const std::string& text) {
  std::string escaped;
  for (const char c : text) {
    if (c == '*' || c == '?' || c == '[' || c == '\\') escaped += '\\';
    escaped += c;
  }
  return escaped;
}

// The regular files matching `pattern` (relative to `base` unless absolute), sorted by path.
std::vector<std::filesystem::path> ExpandGlob(const std::filesystem::path& base,
                                              const std::string& pattern) {
  std::string full = pattern;
  if (std::filesystem::path(pattern).is_relative() && !base.empty()) {
    full = EscapeGlob((base / "").string()) + pattern;
  }
  glob_t matches{};
  const int status = glob(full.c_str(), 0, nullptr, &matches);
  std::vector<std::filesystem::path> files;
  if (status == 0) {
    for (std::size_t i = 0; i < matches.gl_pathc; ++i) {
      const std::filesystem::path path = matches.gl_pathv[i];
      std::error_code error;
      if (std::filesystem::is_regular_file(path, error)) files.push_back(path);
    }
  }
  globfree(&matches);
  std::sort(files.begin(), files.end(),
            [](const auto& a, const auto& b) { return a.string() < b.string(); });
  return files;
}

// Adds the scenario file `path`, selected by `key`, to `config`, loading it; `detail` (e.g. the
// index row) completes a duplicate-name message.
void AddScenario(const std::filesystem::path& path, const std::string& key,
                 const std::string& detail, const yaml::YamlLocations& locations,
                 std::set<std::string>* names, ExperimentConfig* config) {
  config->scenario_files.push_back(path);
  config->scenarios.push_back(LoadScenario(path));
  if (!names->insert(config->scenarios.back().name).second) {
    locations.Fail(key, "scenarios with distinct names",
                   "a second scenario named '" + config->scenarios.back().name + "'" + detail);
  }
}

// The rows of the index `fields` selects, their scenario files added to `config`.
void SelectFromIndex(const IndexSelectionFields& fields, const std::string& key,
                     const std::filesystem::path& base, const yaml::YamlLocations& locations,
                     std::set<std::string>* names, ExperimentConfig* config) {
  std::filesystem::path path = fields.index;
  if (path.is_relative()) path = base / path;
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    const bool exists = std::filesystem::exists(path, error);
    locations.Fail(key + ".index", "an existing scenario index (a CSV file such as index.csv)",
                   "'" + path.string() + "' (" +
                       (error ? error.message() : exists ? "not a file" : "not found") + ")");
  }
  const ScenarioIndex index = ReadScenarioIndex(path);
  const std::string index_name = path.filename().string();
  ScenarioFilter filter;
  std::vector<std::size_t> rows;
  const std::string where_key = key + ".where";
  const std::string expected_filter = "a filter over the columns of " + index_name;
  try {
    if (fields.where) filter = ScenarioFilter::Parse(*fields.where);
    rows = filter.Select(index);
  } catch (const FilterError& filter_error) {
    locations.Fail(where_key, expected_filter,
                   "'" + fields.where.value_or("") + "' (" + filter_error.what() + ")");
  }
  if (rows.empty()) {
    if (fields.where) {
      locations.Fail(where_key,
                     fmt::format("a filter that matches at least one of the {} scenario{} of {}",
                                 index.rows.size(), index.rows.size() == 1 ? "" : "s",
                                 index_name),
                     "'" + *fields.where + "', which matches none");
    }
    locations.Fail(key + ".index", "a scenario index with at least one scenario",
                   "'" + path.string() + "' (no rows)");
  }
  if (fields.limit && rows.size() > static_cast<std::size_t>(*fields.limit)) {
    rows.resize(static_cast<std::size_t>(*fields.limit));
  }
  for (const std::size_t r : rows) {
    const ScenarioIndex::Row& row = index.rows[r];
    const std::filesystem::path scenario_file = index.ScenarioFile(row);
    const std::string where_row = fmt::format("{}:{}", index_name, row.line);
    if (!std::filesystem::exists(scenario_file, error)) {
      locations.Fail(key + ".index", "an index whose scenario files exist",
                     "'" + scenario_file.string() + "' at " + where_row + " (" +
                         (error ? error.message() : "not found") + ")");
    }
    AddScenario(scenario_file, key, " (" + where_row + ")", locations, names, config);
    const std::string& indexed = index.Cell(row, "scenario");
    if (config->scenarios.back().name != indexed) {
      locations.Fail(key + ".index", "each row's scenario to be the name in its file",
                     fmt::format("'{}' at {} but '{}' in {}", indexed, where_row,
                                 config->scenarios.back().name, scenario_file.string()));
    }
  }
}

// Expands the `scenarios` entries (paths, globs, index selections) into config->scenario_files
// and config->scenarios, and records each entry in config->scenario_sources.
void SelectScenarios(const std::vector<yaml::RawNode>& entries, const std::filesystem::path& base,
                     yaml::YamlLocations* locations, ExperimentConfig* config) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const yaml::RawNode& raw = entries[i];
    const std::string key = fmt::format("scenarios[{}]", i);
    locations->Record(key, raw.line);
    ScenarioSource source;
    source.first = config->scenario_files.size();
    if (raw.node.IsScalar() && !IsGlob(raw.node.Scalar())) {
      source.kind = ScenarioSource::Kind::kPath;
      source.text = raw.node.Scalar();
      std::filesystem::path path = source.text;
      if (path.is_relative()) path = base / path;
      std::error_code error;  // e.g. a name too long for the file system: not found, no throw
      if (!std::filesystem::exists(path, error)) {
        locations->Fail(key, "an existing scenario file",
                        "'" + path.string() + "' (" + (error ? error.message() : "not found") +
                            ")");
      }
      AddScenario(path, key, "", *locations, &names, config);
    } else if (raw.node.IsScalar()) {
      source.kind = ScenarioSource::Kind::kGlob;
      source.text = raw.node.Scalar();
      const std::vector<std::filesystem::path> files = ExpandGlob(base, source.text);
      if (files.empty()) {
        const std::filesystem::path shown =
            std::filesystem::path(source.text).is_relative() ? base / source.text
                                                              : std::filesystem::path(source.text);
        locations->Fail(key, "a glob that matches at least one scenario file",
                        "'" + shown.string() + "', which matches none");
      }
      for (const std::filesystem::path& path : files) {
        AddScenario(path, key, " (" + path.string() + ")", *locations, &names, config);
      }
    } else if (raw.node.IsMap()) {
      IndexSelectionFields fields;
      yaml::LoadYamlNode(raw.node, key, locations, &fields);
      source.kind = ScenarioSource::Kind::kIndex;
      source.text = fields.index.string();
      source.where = fields.where.value_or("");
      source.limit = fields.limit;
      SelectFromIndex(fields, key, base, *locations, &names, config);
    } else {
      locations->Fail(key,
                      "a scenario file, a glob or a mapping {index: FILE, where: FILTER, limit: N}",
                      yaml::internal::Describe(raw.node));
    }
    source.count = config->scenario_files.size() - source.first;
    config->scenario_sources.push_back(std::move(source));
  }
}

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

namespace {

void EmitSettings(YAML::Emitter& out, const SimulationSettings& s) {
  out << YAML::Key << "sensing_range_m" << YAML::Value << yaml::FormatDouble(s.sensing_range);
  out << YAML::Key << "v_des_mps" << YAML::Value << yaml::FormatDouble(s.v_des);
  out << YAML::Key << "observation_noise" << YAML::Value << YAML::BeginMap << YAML::Key
      << "position_variance" << YAML::Value << yaml::FormatDouble(s.noise.position_variance)
      << YAML::Key << "velocity_variance" << YAML::Value
      << yaml::FormatDouble(s.noise.velocity_variance) << YAML::Key << "heading_variance"
      << YAML::Value << yaml::FormatDouble(s.noise.heading_variance) << YAML::EndMap;
  out << YAML::Key << "vehicle_limits" << YAML::Value << YAML::BeginMap
      << YAML::Key << "a_min_mps2" << YAML::Value << yaml::FormatDouble(s.limits.a_min)
      << YAML::Key << "a_max_mps2" << YAML::Value << yaml::FormatDouble(s.limits.a_max)
      << YAML::Key << "dtheta_max_deg" << YAML::Value << yaml::FormatDegrees(s.limits.dtheta_max)
      << YAML::EndMap;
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

PaperTableOptions ExperimentConfig::PaperTables() const {
  PaperTableOptions options = tables;
  for (const PlannerEntry& entry : planners) {
    if (!entry.label.empty() && options.labels.count(entry.name) == 0) {
      options.labels[entry.name] = entry.label;
    }
  }
  return options;
}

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
  out << YAML::Key << "reference" << YAML::Value << config.ReferenceVariant();
  out << YAML::Key << "scenarios" << YAML::Value << YAML::BeginSeq;
  for (const auto& path : config.scenario_files) out << path.string();
  out << YAML::EndSeq;
  // How the list was selected, when not by plain paths alone (so a config of plain paths writes
  // the same manifest as before globs and indexes existed).
  const bool selected = std::any_of(
      config.scenario_sources.begin(), config.scenario_sources.end(),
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
