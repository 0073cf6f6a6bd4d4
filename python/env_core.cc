#include "python/env_core.h"

#include <stdexcept>
#include <utility>

#include "planners/pomdp_abt/paper_reward.h"
#include "utilities/seeds.h"

namespace merge::python {

EnvCore::EnvCore(std::shared_ptr<const LoadedScenario> scenario, EnvOptions options)
    : scenario_(std::move(scenario)), options_(std::move(options)) {
  if (scenario_ == nullptr) throw std::invalid_argument("EnvCore: no scenario");
  options_.settings.replay_recorded_ego = false;
  options_.settings.ego_absent = false;
}

ObservationFeatures EnvCore::Reset(std::uint64_t seed, int run) {
  if (run < 0) throw std::invalid_argument("Env.reset: run must be >= 0");
  seed_ = seed;
  run_ = run;
  steps_ = 0;
  const std::string& name = scenario_->spec().name;
  observation_seed_ = ObservationSeed(seed, name, run);
  traffic_seed_ = TrafficSeed(seed, name, run);
  SimulationSettings settings = options_.settings;
  settings.traffic_seed = traffic_seed_;
  simulation_ = std::make_unique<ClosedLoopSimulation>(*scenario_, settings, observation_seed_);
  simulation_->AdvanceToNextCall();  // at the start frame a call is due unless the run is empty
  return EncodeObservation(simulation_->ObservationNow(), options_.features);
}

EnvCore::StepResult EnvCore::Step(const EgoControl& control) {
  if (simulation_ == nullptr) throw std::logic_error("Env.step before Env.reset");
  if (simulation_->done()) throw std::logic_error("Env.step after the episode ended (call reset)");
  const EgoState before = simulation_->ego_state();
  const TerminationReason reason_before = simulation_->trace().termination;
  ControlDecision decision;
  decision.control = control;
  decision.record.requested_a = control.a;
  decision.record.requested_dtheta = control.dtheta;
  simulation_->Apply(decision);
  const EgoControl held = simulation_->held_control();
  simulation_->AdvanceToNextCall();
  ++steps_;
  StepResult result;
  const TerminationReason reason = simulation_->trace().termination;
  // The step into the first collision / off-road state carries r_crash.
  const bool crashed = reason != reason_before && (reason == TerminationReason::kCollision ||
                                                   reason == TerminationReason::kOffRoad);
  result.reward = PaperStepReward(scenario_->road(), scenario_->target_lane(), before, held,
                                  crashed, options_.reward);
  if (simulation_->done()) {
    result.terminated = reason != TerminationReason::kDuration;
    result.truncated = reason == TerminationReason::kDuration;
  }
  result.observation = EncodeObservation(simulation_->ObservationNow(), options_.features);
  return result;
}

const SimulationTrace& EnvCore::trace() const {
  if (simulation_ == nullptr) throw std::logic_error("Env: no episode yet (call reset)");
  return simulation_->trace();
}

RunMetrics EnvCore::Metrics() const { return ComputeRunMetrics(trace(), MetricsSettings{}); }

}  // namespace merge::python
