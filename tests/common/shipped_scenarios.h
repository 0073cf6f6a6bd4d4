#pragma once
// The shipped paper scenarios (configs/scenarios/scenario1..3.yaml), loaded for tests.

#include <filesystem>
#include <memory>
#include <string>

#include "scenarios/scenario.h"

namespace merge::testing {

/// configs/scenarios/scenario<index>.yaml (index 1 to 3) with its recording and map.
inline std::shared_ptr<const LoadedScenario> LoadShippedScenario(int index) {
  const std::filesystem::path file = std::filesystem::path(MERGE_SOURCE_DIR) / "configs" /
                                     "scenarios" / ("scenario" + std::to_string(index) + ".yaml");
  return LoadedScenario::Load(LoadScenario(file));
}

}  // namespace merge::testing
