#pragma once
// Parameters of the ABT solver. Defaults are the paper's Table 1 (c = 200000, N = 10,
// n_ep = 10000, n_par = 1000, gamma = 1).

#include <string>
#include <string_view>

namespace merge::abt {

/// Where an episode stops descending (besides terminal states and the depth limit).
enum class EpisodeEnd {
  /// TAPIR's UCB search: the episode ends right after the first action that had never been
  /// tried at its belief node; the heuristic values the state it reached. The tree grows by one
  /// action node per episode (the usual Monte Carlo tree search expansion).
  kAfterNewAction,
  /// Every episode runs to the depth limit N (or a terminal state); below the tree's frontier
  /// actions are still chosen untried-first, so the new nodes form a random rollout that is
  /// stored in the tree. The heuristic values the state at depth N.
  kAtDepth,
};

std::string_view ToString(EpisodeEnd episode_end);

struct SolverParams {
  /// n_ep: episodes per Plan() call. 0 = no episode limit (time_budget_ms must then be > 0,
  /// or deadline_from_caller set).
  int episodes = 10000;
  /// With a reused subtree (the real observation mapped onto an edge of the previous tree), the
  /// episodes already through the new root count towards `episodes`: Plan() runs only the
  /// missing ones (at least one). TAPIR's way of saving time by reuse; off, every Plan() runs
  /// `episodes` new ones.
  bool episodes_include_reused = false;
  /// Every Plan() call gets a deadline (Plan(deadline)): with episodes = 0 and time_budget_ms = 0
  /// that deadline alone ends the search, and Plan() without one throws std::logic_error.
  bool deadline_from_caller = false;
  /// Wall-clock budget per Plan() call [ms], measured with std::chrono::steady_clock (not CPU
  /// time). 0 = no time limit. With both limits set, Plan() stops at whichever comes first.
  double time_budget_ms = 0.0;
  /// N: maximal number of actions of an episode, counted from the current root.
  int max_depth = 10;
  /// c: UCB exploration constant, in the model's reward units.
  double ucb_c = 200000.0;
  /// gamma in (0, 1].
  double discount = 1.0;
  /// n_par: particles the root belief is replenished to after each Update().
  int num_particles = 1000;
  /// Mapping radius for models with ObservationDistance (unused for exact matching); in the
  /// units of the model's distance.
  double observation_threshold = 0.0;
  /// Cap on the rejection-sampling attempts of particle replenishment, as a multiple of
  /// num_particles (0 disables rejection sampling; then only Model::MakeParticles refills).
  double replenish_attempts_per_particle = 10.0;
  EpisodeEnd episode_end = EpisodeEnd::kAfterNewAction;
  /// Pool slots (states, entries, belief nodes) created at Reset() so that the first planning
  /// steps do not allocate while they run. 0 = num_particles + 4 * episodes. Without an episode
  /// limit it also says how many episodes a search is expected to run: (reserve_slots -
  /// num_particles) / 3 (the action nodes are sized for those).
  int reserve_slots = 0;

  /// True if the parameters are usable; otherwise *error (if given) names the violated bound.
  bool IsValid(std::string* error = nullptr) const;
};

}  // namespace merge::abt
