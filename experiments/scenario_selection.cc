// The `scenarios` of an experiment config: files, globs and selections from a scenario index or
// a generated suite (experiment_config.h).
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
#include "scenarios/mining/scenario_index.h"
#include "scenarios/suite/suite.h"

namespace merge::config_internal {

namespace {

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
                   fmt::format("'{}' ({})", path.string(),
                               error    ? error.message()
                               : exists ? std::string("not a file")
                                        : std::string("not found")));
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
                                 index.rows.size(), index.rows.size() == 1 ? "" : "s", index_name),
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

}  // namespace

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
        locations->Fail(
            key, "an existing scenario file",
            "'" + path.string() + "' (" + (error ? error.message() : "not found") + ")");
      }
      AddScenario(path, key, "", *locations, &names, config);
    } else if (raw.node.IsScalar()) {
      source.kind = ScenarioSource::Kind::kGlob;
      source.text = raw.node.Scalar();
      const std::vector<std::filesystem::path> files = ExpandGlob(base, source.text);
      if (files.empty()) {
        const std::filesystem::path shown = std::filesystem::path(source.text).is_relative()
                                                ? base / source.text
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

}  // namespace merge::config_internal
