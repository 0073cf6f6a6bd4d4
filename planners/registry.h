#pragma once
// Planner type name -> factory taking the planner's typed params from YAML. Every planner folder
// provides one factory function; planners/registry.cc lists them, one line each. The runner builds
// a fresh planner for every run (OMPL's allocator idea), so no state leaks between runs.

#include <concepts>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "planners/planner.h"
#include "utilities/yaml_fields.h"

namespace merge {

/// Builds a planner from its `params` mapping (absent: all defaults). Must read the params
/// strictly (yaml::LoadYamlNode on a struct with Serialize) so an unknown or bad param is an
/// error naming file, line and key.
using PlannerFactory = std::function<std::unique_ptr<Planner>(const yaml::RawNode& params)>;

struct PlannerRegistration {
  std::string type;         ///< e.g. "idm_mobil"
  std::string description;  ///< one line for --help and error messages
  PlannerFactory factory;
};

/// Every registered planner type, in registry order.
const std::vector<PlannerRegistration>& RegisteredPlanners();

/// The names of RegisteredPlanners(), comma separated.
std::string RegisteredPlannerTypes();

/// Creates a planner of `type`. Throws yaml::YamlError for an unknown type (listing the valid
/// ones; `where` names the config key) or for bad params.
std::unique_ptr<Planner> CreatePlanner(const std::string& type, const yaml::RawNode& params);

/// Tests only: adds `registration` after the built-in planners for the rest of the process (e.g.
/// a planner that crashes, to test run_experiment --isolate). Not thread-safe: call before any
/// experiment starts. Throws std::invalid_argument if the type is already registered.
void RegisterPlannerForTesting(PlannerRegistration registration);

/// Helper for factories: reads `params` strictly into a default-constructed Params, then, when
/// Params has `bool IsValid(std::string* error) const`, runs that check too, so that a value the
/// field reader accepts but the planner does not (a cross-field constraint, a list entry) is a
/// yaml::YamlError at the params' file and line like any other bad value, never an exception from
/// the planner's constructor that the config validation does not catch.
template <typename Params>
Params ReadPlannerParams(const yaml::RawNode& params) {
  Params value;
  if (params.present()) yaml::LoadRawNode(params, &value);
  if constexpr (requires(const Params& p, std::string* error) {
                  { p.IsValid(error) } -> std::convertible_to<bool>;
                }) {
    std::string error;
    if (!value.IsValid(&error)) {
      throw yaml::YamlError(params.file, params.line, params.path.empty() ? "params" : params.path,
                            "parameters the planner accepts", error);
    }
  }
  return value;
}

}  // namespace merge
