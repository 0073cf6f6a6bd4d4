#pragma once
// The shipped paper scenarios (configs/scenarios/scenario1..3.yaml), loaded for tests.

#include <filesystem>
#include <memory>
#include <string>

#include "scenarios/scenario.h"
#include "simulation/simulator.h"

namespace merge::testing {

/// configs/scenarios/scenario<index>.yaml (index 1 to 3) with its recording and map.
inline std::shared_ptr<const LoadedScenario> LoadShippedScenario(int index) {
  const std::filesystem::path file = std::filesystem::path(MERGE_SOURCE_DIR) / "configs" /
                                     "scenarios" / ("scenario" + std::to_string(index) + ".yaml");
  // With its recording's driver calibration (fitted once, then read from the dataset's
  // calibration folder), so that the scenario runs in every traffic mode.
  TrafficSettings calibrated;
  calibrated.mode = TrafficMode::kReactive;
  RecordingCache recordings;
  return LoadedScenario::Load(LoadScenario(file), &recordings, calibrated);
}

}  // namespace merge::testing
