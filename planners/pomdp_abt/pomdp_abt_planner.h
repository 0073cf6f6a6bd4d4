#pragma once
// The paper's planner ("pomdp_abt"): the on-ramp merging POMDP (merging_model.h) solved online
// by the Adaptive Belief Tree algorithm (planners/pomdp_abt/solver/abt_solver.h).
//
// External documentation:
//  - A. Kollarcik, Z. Hanzalek, "POMDP-Based Trajectory Planning for On-Ramp Highway Merging"
//    (../shared/reference/pomdp-onramp-merging-paper.tex): the model, Table 1's parameters.
//  - H. Kurniawati, V. Yadav, "An Online POMDP Solver for Uncertainty Planning in Dynamic
//    Environment", ISRR 2013; D. Klimenko, J. Song, H. Kurniawati, "TAPIR: A software toolkit for
//    approximating and adapting POMDP solutions online", ACRA 2014: the solver.
//
// One planning call:
//  1. The Observation is reduced to a MergeMeasurement: the exact ego and the nearest
//     belief.max_vehicles measured vehicles (track id order) with their lane probabilities.
//  2. Belief update (paper section 2.3): the model observation of the measured vehicles is
//     passed to Solver::Update with the action executed since the previous call, between
//     MergingModel::BeginUpdate / EndUpdate. With the default observation settings the new root
//     is made by rejection sampling: the previous root's particles propagated with that action
//     and kept where their observation is within observation.update_threshold_m of the real one,
//     up to n_par; if that falls short (depleted), new particles are sampled from the
//     measurement (MergingModel::MakeParticles). A subtree is reused only with a finite search
//     threshold (merging_model.h, "Observation mapping", says why the default does not). Then the
//     measured ego becomes the root's ego (merging_model.h, "Belief and ego").
//     The belief is instead rebuilt from the measurement alone (a fresh tree of n_par particles)
//     when: it is the first call; the set of measured track ids changed (a vehicle entered or
//     left the sensing range: the state's vehicle set is fixed within a tree); the observation
//     does not continue the previous one (time not previous + period, or the measured ego farther
//     than belief.rebuild_ego_error_m from the model's prediction); or the update left no particle.
//  3. Solver::Plan runs n_ep episodes (or until the time budget) and returns the action of best
//     mean value (paper eq. policy); the control is that action's (a, Delta theta).
// Time: the call is held to min(runner's budget, solver.time_budget_ms) from its start, the
// update and any rebuild included. The update's rejection sampling stops at belief.update_share
// of it; the search stops kSearchReserve before its end (what follows the search -- choosing
// the action, the stats -- takes microseconds). At Table 1's settings (10,000 episodes, no time
// budget, 1 s period) the episode count ends the search and the clock never decides.
// The planner's randomness is one generator seeded at Reset; with the episode limit (no time
// budget) a seed fixes every control.
// Root-parallel mode (solver.threads = T > 1): T trees, each with its own model, belief and
// generator (the first seeded as above, tree k by the seed mixed with k), do steps 2-3 at once on
// TBB threads with n_ep / T episodes each; the root actions' visits and mean returns are pooled
// over the trees (visit-weighted means) and the best pooled mean is the control. Stats then
// sum episodes and model_steps over the trees and report the others for the first tree.
//
// Stats per call (PlanResult::stats, written into the trace's plan rows):
//   episodes, model_steps, stop_by_time (0/1), tree_belief_nodes, tree_action_nodes,
//   tree_entries, root_particles (after the update), particles_kept (of a reused child before
//   replenishment), particles_replenished (rejection sampling), particles_from_measurement
//   (MakeParticles, or all of them after a rebuild), depleted (0/1), depletions (count in the
//   run), observation_in_tree (0/1: a subtree was reused),
//   belief_rebuilt (0/1), rebuild_reason (0 none, 1 first call, 2 vehicle set changed,
//   3 discontinuity, 4 empty belief), belief_rebuilds (count in the run), vehicles,
//   action (index), action_value (its mean discounted return), action_visits,
//   ego_prediction_error_m, update_ms, solver_ms, update_stopped_by_time (0/1), reused_episodes
//   (episodes through the root before the search: a reused subtree), threads (when > 1).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "planners/planner.h"
#include "planners/pomdp_abt/merging_model.h"
#include "planners/pomdp_abt/pomdp_abt_params.h"
#include "planners/pomdp_abt/solver/abt_solver.h"
#include "utilities/yaml_fields.h"

namespace merge {

class PomdpAbtPlanner : public Planner {
 public:
  /// Throws std::invalid_argument if !params.IsValid().
  explicit PomdpAbtPlanner(PomdpAbtParams params = {});
  ~PomdpAbtPlanner() override;

  std::string type() const override { return "pomdp_abt"; }
  std::vector<std::string> StatKeys() const override {
    return {"action",
            "action_value",
            "action_visits",
            "belief_rebuilds",
            "belief_rebuilt",
            "depleted",
            "depletions",
            "ego_prediction_error_m",
            "episodes",
            "model_steps",
            "observation_in_tree",
            "particles_from_measurement",
            "particles_kept",
            "particles_replenished",
            "rebuild_reason",
            "reused_episodes",
            "root_particles",
            "solver_ms",
            "stop_by_time",
            "threads",
            "tree_action_nodes",
            "tree_belief_nodes",
            "tree_entries",
            "update_ms",
            "update_stopped_by_time",
            "vehicles"};
  }
  /// solver.time_budget_ms where set (the call, belief update included, is held to it).
  double OwnBudgetMs() const override;
  const PomdpAbtParams& params() const { return params_; }

  /// The model and solver of the current run (after Reset; for tests and benchmarks); with
  /// solver.threads > 1 those of the first tree.
  MergingModel* model() { return workers_.empty() ? nullptr : workers_[0].model.get(); }
  abt::Solver<MergingModel>* solver() {
    return workers_.empty() ? nullptr : workers_[0].solver.get();
  }

 protected:
  void DoReset(std::uint64_t seed, const ScenarioContext& context) override;
  PlanResult DoPlan(const Observation& observation, const PlanningBudget& budget) override;

 private:
  // One search tree with its model (the model holds the tree's measurement and root ego): one
  // per solver.threads, each with its own random stream.
  struct Worker {
    std::unique_ptr<MergingModel> model;
    std::unique_ptr<abt::Solver<MergingModel>> solver;
    std::uint64_t seed = 0;
    abt::UpdateResult update;
    abt::PlanResult plan;
  };
  void Rebuild(Worker& worker, const MergeMeasurement& measurement, int time_index);
  // The belief update (or rebuild, reason != 0) and search of one tree.
  void RunWorker(Worker& worker, const MergeMeasurement& measurement, int reason, int time_index,
                 const PlanningBudget& budget);

  PomdpAbtParams params_;
  ScenarioContext context_;
  std::uint64_t seed_ = 0;
  std::vector<Worker> workers_;
  bool has_tree_ = false;
  bool first_reset_ = true;
  int last_action_ = -1;
  double last_time_ = 0.0;
  EgoState last_ego_;
  int time_index_ = 0;
  int rebuilds_ = 0;
};

/// Registry factory: reads `params` strictly into PomdpAbtParams (yaml::YamlError on an unknown
/// key or a bad value).
std::unique_ptr<Planner> MakePomdpAbtPlanner(const yaml::RawNode& params);

}  // namespace merge
