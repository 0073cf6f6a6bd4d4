// Sweeps and planner variants of an experiment config (experiment_config.h): the settings a sweep
// may vary, a variant per combination of swept values, and their validation.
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

namespace merge {
namespace config_internal {

// ---- Sweepable settings -------------------------------------------------------------------------
namespace {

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

}  // namespace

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

namespace {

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

}  // namespace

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

namespace {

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

}  // namespace config_internal

using config_internal::Assignment;
using config_internal::MakeVariant;
using config_internal::ValidateVariant;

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

}  // namespace merge
