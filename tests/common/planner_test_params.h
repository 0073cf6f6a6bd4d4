#pragma once
// The params the registry-wide planner tests (conformance, closed loop) create each planner type
// with: none (every default) for every type but "python", which has no default class and runs
// the example random-shooting planner (examples/python/random_shooting.py).

#include <string>

#include <yaml-cpp/yaml.h>

#include "utilities/yaml_fields.h"

namespace merge {

inline yaml::RawNode PlannerTestParams(const std::string& type) {
  if (type != "python") return yaml::RawNode{};
  const YAML::Node node = YAML::Load(std::string("{module: random_shooting:RandomShootingPlanner, "
                                                 "python_path: [") +
                                     MERGE_SOURCE_DIR + "/examples/python]}");
  return yaml::RawNode{node, std::string(MERGE_SOURCE_DIR) + "/tests/planner_test_params", "params",
                       1};
}

}  // namespace merge
