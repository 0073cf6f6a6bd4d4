#pragma once
// The C++ half of merge_bench.Env (issue 21): one scenario's closed-loop simulation
// (simulation/simulator.h) stepped one control period per call, with the observation arrays
// (simulation/observation_features.h) and the paper's reward (planners/pomdp_abt/paper_reward.h).
// Episode `run` of experiment seed `seed` draws its observation noise and traffic drivers from
// the streams the runner uses for run `run` of the scenario (utilities/seeds.h), so a policy
// run here and the same policy run by run_experiment give the same trace.

#include <cstdint>
#include <memory>
#include <optional>

#include "metrics/run_metrics.h"
#include "planners/pomdp_abt/pomdp_abt_params.h"
#include "simulation/observation_features.h"
#include "simulation/simulator.h"

namespace merge::python {

struct EnvOptions {
  std::uint64_t seed = 1;                 ///< the experiment seed
  SimulationSettings settings;            ///< control period, noise, limits, traffic, guard
  PomdpAbtRewardSettings reward;          ///< the reward's weights (Table 1 by default)
  ObservationFeatureSettings features;
};

class EnvCore {
 public:
  EnvCore(std::shared_ptr<const LoadedScenario> scenario, EnvOptions options);

  /// Starts episode `run` of experiment seed `seed` and returns its first observation.
  ObservationFeatures Reset(std::uint64_t seed, int run);

  struct StepResult {
    ObservationFeatures observation;
    double reward = 0.0;
    bool terminated = false;  ///< a collision, off the road, or the ego left the map
    bool truncated = false;   ///< the scenario's duration ended
  };
  /// Holds `control` for one control period (clamped and guarded as in the runner). Throws
  /// std::logic_error before Reset or after the episode ended.
  StepResult Step(const EgoControl& control);

  bool started() const { return simulation_ != nullptr; }
  bool done() const { return simulation_ == nullptr || simulation_->done(); }
  const SimulationTrace& trace() const;
  /// The episode's metrics (as runs.csv has them), computed from the trace so far.
  RunMetrics Metrics() const;

  const LoadedScenario& scenario() const { return *scenario_; }
  const EnvOptions& options() const { return options_; }
  std::uint64_t seed() const { return seed_; }
  int run() const { return run_; }
  std::uint64_t observation_seed() const { return observation_seed_; }
  std::uint64_t traffic_seed() const { return traffic_seed_; }
  /// Steps taken in the episode.
  int steps() const { return steps_; }

 private:
  std::shared_ptr<const LoadedScenario> scenario_;
  EnvOptions options_;
  std::unique_ptr<ClosedLoopSimulation> simulation_;
  std::uint64_t seed_ = 0;
  int run_ = 0;
  std::uint64_t observation_seed_ = 0;
  std::uint64_t traffic_seed_ = 0;
  int steps_ = 0;
};

}  // namespace merge::python
