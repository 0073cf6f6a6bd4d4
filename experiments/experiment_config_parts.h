#pragma once
// What the parts of the experiment config's loader share (internal to experiments/: the loader
// experiment_config.cc, the sweeps and variants config_variants.cc, the scenario selection
// scenario_selection.cc).

#include <filesystem>
#include <string>
#include <vector>

#include "experiments/experiment_config.h"
#include "utilities/yaml_fields.h"

namespace merge::config_internal {

// A setting a sweep may vary (config_variants.cc lists them).
struct SettingSpec {
  const char* name;
  double lo, hi;      // accepted closed range (of the value as written, e.g. degrees)
  bool exclusive_lo;  // lo itself is not accepted (a period or budget of 0)
  const char* expected;
};

/// The sweepable setting `name`, or nullptr.
const SettingSpec* FindSetting(const std::string& name);
/// Every sweepable setting's name, comma separated.
std::string SettingNames();
/// The components of a dotted params path.
std::vector<std::string> SplitPath(const std::string& path);

/// Resolves the `scenarios` entries (files, globs, index selections) against `base` into
/// config->scenario_files and config->scenario_sources; throws yaml::YamlError at the entry.
void SelectScenarios(const std::vector<yaml::RawNode>& entries, const std::filesystem::path& base,
                     yaml::YamlLocations* locations, ExperimentConfig* config);

}  // namespace merge::config_internal
