#pragma once
// Result and diagnostic types of the ABT solver's Plan() and Update().

#include <cstdint>
#include <string_view>

namespace merge::abt {

/// Outcome of Plan().
enum class PlanStatus {
  kOk,              ///< episodes were run and `action` is the policy's choice
  kEmptyBelief,     ///< the root holds no particles (depleted, no MakeParticles): no action
  kTerminalBelief,  ///< every root particle is terminal: nothing left to plan
};

/// Outcome of Update().
enum class UpdateStatus {
  kOk,           ///< the new root holds at least one particle
  kEmptyBelief,  ///< the new root holds no particle; Plan() will report kEmptyBelief
};

/// Which limits Plan() was asked to respect.
enum class BudgetMode { kEpisodes, kTime, kEpisodesOrTime };
/// Which limit ended the last Plan().
enum class StopReason { kEpisodes, kTime };

std::string_view ToString(PlanStatus status);
std::string_view ToString(UpdateStatus status);
std::string_view ToString(BudgetMode mode);
std::string_view ToString(StopReason reason);

/// What the belief update (tree reuse + particle replenishment) did.
struct UpdateStats {
  /// The real observation mapped to an existing observation edge of the executed action (the
  /// subtree was reused); false if a fresh root had to be created.
  bool observation_in_tree = false;
  int particles_before = 0;       ///< particles of the new root before replenishment
  int replenish_attempts = 0;     ///< model steps spent on rejection sampling
  bool replenish_stopped_by_time = false;  ///< the update's deadline ended rejection sampling
  int particles_replenished = 0;  ///< particles added by rejection sampling
  int particles_from_model = 0;   ///< particles added by Model::MakeParticles
  int root_particles = 0;         ///< particles of the new root after the update
  /// Rejection sampling could not reach n_par particles (capped attempts), never silent.
  bool depleted = false;
  double elapsed_ms = 0.0;  ///< wall time of Update() (steady_clock) [ms]
};

struct UpdateResult {
  UpdateStatus status = UpdateStatus::kOk;
  UpdateStats stats;
};

/// Per planning step diagnostics.
struct PlanStats {
  /// The budget clock: wall time, not CPU time.
  static constexpr std::string_view kBudgetClock = "std::chrono::steady_clock";

  int episodes = 0;                ///< episodes run by this Plan()
  int reused_episodes = 0;         ///< episodes through the root before this Plan() (reuse)
  std::int64_t model_steps = 0;    ///< Model::Step calls made by this Plan()
  BudgetMode budget_mode = BudgetMode::kEpisodes;
  StopReason stop_reason = StopReason::kEpisodes;
  double elapsed_ms = 0.0;         ///< wall time of Plan() (steady_clock) [ms]

  int root_particles = 0;          ///< particles at the root when Plan() started
  int belief_nodes = 0;            ///< live belief nodes in the tree after Plan()
  int action_nodes = 0;            ///< live (tried) action nodes after Plan()
  int entries = 0;                 ///< live history entries (particles of all nodes)

  int action = -1;                 ///< chosen action (best mean value at the root, eq. 3)
  double action_value = 0.0;       ///< its estimated value (mean discounted return)
  int action_visits = 0;           ///< episodes through the chosen root action

  /// The belief update that produced this root (zeros after Reset()).
  UpdateStats last_update;
  /// Number of updates since Reset() whose replenishment ended depleted.
  std::int64_t depletion_count = 0;
};

struct PlanResult {
  PlanStatus status = PlanStatus::kOk;
  int action = -1;  ///< valid when status == kOk
  PlanStats stats;
};

}  // namespace merge::abt
