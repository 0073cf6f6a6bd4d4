#pragma once
// Adaptive Belief Tree (ABT), an online, anytime POMDP solver.
//
// External documentation:
//  - H. Kurniawati, V. Yadav, "An Online POMDP Solver for Uncertainty Planning in Dynamic
//    Environment", Robotics Research (ISRR 2013), Springer 2016.
//  - D. Klimenko, J. Song, H. Kurniawati, "TAPIR: A software toolkit for approximating and
//    adapting POMDP solutions online", ACRA 2014.
//  - the merging paper, section 2.3 (../shared/reference/pomdp-onramp-merging-paper.tex).
//
// The tree: belief nodes hold particles; each belief node has one action node per action
// (visit count, mean discounted return); each action node has observation edges to child belief
// nodes. An episode is a stored sequence of history entries (s, a, o, r) linked backwards; every
// entry is a particle of the belief node it lies in, and the episode's discounted return is
// backed up along its entries (Monte Carlo backup: an action node's value is the mean return of
// the episodes through it, paper eq. 3).
//
// Search: an episode starts from a particle sampled uniformly from the root, then descends:
// at a belief node an untried action is chosen first (uniformly at random among the untried),
// once all were tried UCB picks argmax Q(b,a) + c sqrt(ln N(b) / N(b,a)). The model's Step gives
// (s', o, r); o is mapped to an observation edge (exact match or nearest within a threshold) or
// a new edge and belief node. The episode ends at a terminal state (value 0), at depth N, or --
// with EpisodeEnd::kAfterNewAction, TAPIR's UCB search -- right after an untried action; the
// last state is valued with the model's heuristic.
//
// Belief update and tree reuse (Update): the child belief of the executed action and the real
// observation becomes the root, the rest of the tree is freed. If the new root holds fewer than
// n_par particles, particles of the previous root are propagated with the executed action and
// kept where their observation matches the real one (capped attempts); if that falls short the
// belief is reported depleted and the model's MakeParticles (if any) fills the gap.
//
// Memory: nodes, entries, states and observations live in recycled, segmented pools
// (slot_pool.h); the search loop allocates nothing once the pools are warm (they are pre-sized
// at the first Reset() and kept across Reset() calls, so reuse one solver for many runs).
// Costs to know: the nearest-edge search is linear in the edges of an action node (use
// ObservationKey and the bounded ObservationDistance, or a threshold that merges edges); every
// simulated step stores one particle (24 bytes plus a State), and fresh memory is expensive to
// touch on virtual machines.
//
// A Solver is not thread-safe; use one per thread.
//
// Usage:
//   MyModel model(...);
//   merge::abt::SolverParams params;            // Table 1 defaults
//   merge::abt::Solver<MyModel> solver(model, params);
//   solver.Reset(seed);                         // n_par particles from SampleInitialState
//   while (!done) {
//     merge::abt::PlanResult plan = solver.Plan();
//     if (plan.status != merge::abt::PlanStatus::kOk) break;
//     MyModel::Observation z = Execute(plan.action);   // the real system
//     solver.Update(plan.action, z);
//   }

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "planners/pomdp_abt/solver/model.h"
#include "planners/pomdp_abt/solver/random.h"
#include "planners/pomdp_abt/solver/slot_pool.h"
#include "planners/pomdp_abt/solver/solver_params.h"
#include "planners/pomdp_abt/solver/solver_stats.h"

namespace merge::abt {

/// Visit count and value estimate of one action at the root.
struct ActionValue {
  int visits = 0;     ///< episodes through (root, action)
  double mean = 0.0;  ///< mean discounted return of those episodes
};

template <AbtModel Model>
  requires MatchableObservations<Model>
class Solver {
 public:
  using Clock = std::chrono::steady_clock;
  /// A search reads the clock every this many episodes (an episode takes microseconds; a
  /// steady_clock read on a virtual machine tens of nanoseconds).
  static constexpr int kDeadlineCheckEpisodes = 4;
  /// Rejection sampling reads the clock every this many attempts.
  static constexpr int kDeadlineCheckAttempts = 16;
  using State = typename Model::State;
  using Observation = typename Model::Observation;

  /// The model must outlive the solver. Throws std::invalid_argument if params are invalid or
  /// the model has no actions (or more than 65535).
  Solver(Model& model, SolverParams params) : model_(model), params_(std::move(params)) {
    std::string error;
    if (!params_.IsValid(&error)) throw std::invalid_argument("abt::SolverParams: " + error);
    num_actions_ = static_cast<int>(model_.NumActions());
    if (num_actions_ < 1 || num_actions_ > 65535) {
      throw std::invalid_argument("abt::Solver: Model::NumActions() = " +
                                  std::to_string(num_actions_) + ", must be in [1, 65535]");
    }
    actions_.SetWidth(num_actions_);
  }

  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  /// Drops the tree and makes a root with n_par particles from Model::SampleInitialState; all
  /// later randomness (search, model steps, replenishment) comes from `rng`.
  void Reset(Rng rng) {
    rng_ = rng;
    if (!prototypes_ready_) MakePrototypes();
    states_.ReleaseAll();
    beliefs_.ReleaseAll();
    actions_.ReleaseAll();
    chunks_.ReleaseAll();
    live_action_nodes_ = 0;
    live_entries_ = 0;
    depletion_count_ = 0;
    last_update_ = UpdateStats{};
    root_ = AllocateBelief();
    for (int i = 0; i < params_.num_particles; ++i) {
      const std::int32_t s = states_.Allocate(prototype_state_);
      model_.SampleInitialState(rng_, states_[s]);
      NewEntry(root_, s, /*terminal=*/false);
    }
    last_update_.root_particles = beliefs_[root_].num_particles;
  }
  void Reset(std::uint64_t seed) { Reset(Rng(seed)); }

  /// One planning step: runs episodes from the root until SolverParams::episodes are done or
  /// time_budget_ms has passed (at least one episode), then returns the root action of best
  /// mean value (paper eq. 3). Reset() must have been called.
  PlanResult Plan() {
    if (params_.episodes == 0 && params_.time_budget_ms <= 0.0) {
      throw std::logic_error(
          "abt::Solver::Plan: no episode limit and no time budget; call Plan(deadline)");
    }
    return Plan(Clock::time_point::max());
  }

  /// Plan() that also stops at `deadline` (after at least one episode): the caller's clock for
  /// the whole planning call, of which this search is one part. The clock is read every
  /// kDeadlineCheckEpisodes episodes.
  PlanResult Plan(Clock::time_point deadline) {
    RequireReset("Plan");
    const auto start = Clock::now();
    PlanResult result;
    PlanStats& stats = result.stats;
    stats.budget_mode = BudgetModeOf(params_);
    stats.last_update = last_update_;
    stats.depletion_count = depletion_count_;

    int terminal_particles = 0;
    SnapshotRoot(&terminal_particles);
    stats.root_particles = beliefs_[root_].num_particles;
    if (root_entries_.empty()) {
      result.status =
          terminal_particles > 0 ? PlanStatus::kTerminalBelief : PlanStatus::kEmptyBelief;
      FillTreeStats(&stats);
      stats.elapsed_ms = MsSince(start);
      return result;
    }

    if (params_.time_budget_ms > 0.0) {
      deadline = std::min(
          deadline, start + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double, std::milli>(params_.time_budget_ms)));
    }
    const bool timed = deadline != Clock::time_point::max();
    // A timed search grows the pools near its end, where the tree is largest and a growth step
    // (constructing and faulting in megabytes) overshoots the deadline; so the pools are grown
    // here to the largest tree seen so far plus a quarter.
    if (timed) ReserveAhead();
    const std::int64_t steps_before = model_steps_;
    stats.reused_episodes = RootVisits();
    int target = params_.episodes;
    if (params_.episodes > 0 && params_.episodes_include_reused) {
      target = std::max(1, params_.episodes - stats.reused_episodes);
    }
    int episodes = 0;
    stats.stop_reason = StopReason::kEpisodes;
    while (params_.episodes == 0 || episodes < target) {
      if (timed && episodes > 0 && episodes % kDeadlineCheckEpisodes == 0 &&
          Clock::now() >= deadline) {
        stats.stop_reason = StopReason::kTime;
        break;
      }
      RunEpisode();
      ++episodes;
    }
    stats.episodes = episodes;
    stats.model_steps = model_steps_ - steps_before;
    peak_states_ = std::max<std::size_t>(peak_states_, static_cast<std::size_t>(states_.live()));
    peak_beliefs_ = std::max<std::size_t>(peak_beliefs_, static_cast<std::size_t>(beliefs_.live()));
    peak_action_blocks_ =
        std::max<std::size_t>(peak_action_blocks_, static_cast<std::size_t>(actions_.live()));
    peak_chunks_ = std::max<std::size_t>(peak_chunks_, static_cast<std::size_t>(chunks_.live()));

    const int action = BestRootAction();
    const ActionValue value = RootActionValue(action);
    result.action = action;
    stats.action = action;
    stats.action_value = value.mean;
    stats.action_visits = value.visits;
    FillTreeStats(&stats);
    stats.elapsed_ms = MsSince(start);
    return result;
  }

  /// Belief update after executing `action` in the real system and receiving `observation`:
  /// the matching child belief becomes the root (the rest of the tree is freed), then the root
  /// is replenished to n_par particles as described at the top of this file. Throws
  /// std::invalid_argument for an action out of range.
  UpdateResult Update(int action, const Observation& observation) {
    return Update(action, observation, Clock::time_point::max());
  }

  /// Update() whose rejection sampling stops at `deadline` (the clock is read every
  /// kDeadlineCheckAttempts attempts); the particles still missing then come from the model's
  /// MakeParticles as when the attempts run out (stats.replenish_stopped_by_time).
  UpdateResult Update(int action, const Observation& observation, Clock::time_point deadline) {
    RequireReset("Update");
    const auto start = Clock::now();
    UpdateResult result;
    UpdateStats& stats = result.stats;
    if (action < 0 || action >= num_actions_) {
      throw std::invalid_argument("abt::Solver::Update: action " + std::to_string(action) +
                                  " out of range [0, " + std::to_string(num_actions_) + ")");
    }
    const std::int32_t old_root = root_;

    // Particles of the previous belief, the source for replenishment.
    int terminal_particles = 0;
    SnapshotRoot(&terminal_particles);

    std::int32_t child = internal::kNone;
    if (beliefs_[old_root].action_block != internal::kNone) {
      child = FindChild(beliefs_[old_root].action_block, action, observation,
                        KeyOf(observation));
    }
    stats.observation_in_tree = child != internal::kNone;
    if (child == internal::kNone) {
      child = AllocateBelief();
      ObservationAt(child) = observation;
      beliefs_[child].key = KeyOf(observation);
    }
    stats.particles_before = beliefs_[child].num_particles;

    // Free the old tree below its root first (all but the kept child's subtree), so that
    // replenishment reuses those slots instead of growing the pools by the size of a large tree
    // (a stall of hundreds of milliseconds after a long search); the old root's own particles
    // are the replenishment's sources and go after it.
    FreeBelowExcept(old_root, child);
    Replenish(child, action, observation, deadline, &stats);
    FreeNode(old_root);
    root_ = child;
    BeliefNode& root = beliefs_[root_];
    root.next_sibling = internal::kNone;
    root_entries_.clear();
    root_states_.clear();

    stats.root_particles = root.num_particles;
    if (stats.depleted) ++depletion_count_;
    result.status = stats.root_particles > 0 ? UpdateStatus::kOk : UpdateStatus::kEmptyBelief;
    stats.elapsed_ms = MsSince(start);
    last_update_ = stats;
    return result;
  }

  // ---- Introspection ------------------------------------------------------------------

  int num_actions() const { return num_actions_; }
  const SolverParams& params() const { return params_; }
  Model& model() { return model_; }
  Rng& rng() { return rng_; }

  /// Particles of the current root, terminal ones included (0 before Reset()).
  int RootParticleCount() const {
    return root_ == internal::kNone ? 0 : beliefs_[root_].num_particles;
  }

  /// The current root's non-terminal particles. Valid until the next Plan/Update/Reset.
  ParticleView<State> RootParticles() {
    RequireReset("RootParticles");
    int terminal = 0;
    SnapshotRoot(&terminal);
    return ParticleView<State>(states_.items(), root_states_);
  }

  ActionValue RootActionValue(int action) const {
    if (root_ == internal::kNone) return {};
    const BeliefNode& root = beliefs_[root_];
    if (root.action_block == internal::kNone || action < 0 || action >= num_actions_) return {};
    const ActionSlot& node = actions_.block(root.action_block)[action];
    return {node.visits, node.mean};
  }

  int BeliefNodeCount() const { return beliefs_.live(); }
  int ActionNodeCount() const { return live_action_nodes_; }
  int EntryCount() const { return live_entries_; }
  std::int64_t depletion_count() const { return depletion_count_; }

 private:
  /// Particles of a belief node are stored in chunks of this many history entries.
  static constexpr int kChunk = 8;

  struct BeliefNode {
    double key = 0.0;                              // ObservationKey of the edge into the node
    std::int32_t next_sibling = internal::kNone;   // next child of the same action node
    std::int32_t head_chunk = internal::kNone;     // newest particle chunk (partly filled)
    std::int32_t num_particles = 0;                // history entries in this node
    std::int32_t action_block = internal::kNone;   // action nodes, made on the first visit
    std::int32_t allowed = 0;                      // actions that may be tried (order prefix)
    std::int32_t tried = 0;                        // actions tried so far
  };

  // Slot k of a belief node's action block: the action node of action k, and entry k of the
  // node's action order (allowed actions first; the tried ones form its prefix).
  struct ActionSlot {
    double mean = 0.0;                           // Q(b, a): mean discounted return
    std::int32_t visits = 0;                     // N(b, a)
    std::int32_t first_child = internal::kNone;  // head of the observation edge list
    std::uint16_t order = 0;
    // 1 / sqrt(N(b, a)), kept by Backup: UCB then takes one square root per node instead of one
    // per action (the slot stays 24 bytes).
    float inv_sqrt_visits = 0.0f;
  };

  // One history entry of an episode: the particle `state` in its belief node, reached from
  // entry `prev` by the transition (prev's state, a, o, reward), where a is action `action` of
  // the action block `action_block` and o the edge into this node. prev is kNone for particles
  // that no episode reached (initial belief, replenished) and is stale for particles of the
  // current root (the entries above it are freed).
  struct Entry {
    double reward = 0.0;
    std::int32_t state = internal::kNone;
    std::int32_t prev = internal::kNone;
    std::int32_t action_block = internal::kNone;
    std::uint16_t action = 0;
    std::uint8_t terminal = 0;
  };

  void RequireReset(const char* caller) const {
    if (root_ == internal::kNone) {
      throw std::logic_error(std::string("abt::Solver::") + caller +
                             ": call Reset() before planning");
    }
  }

  static BudgetMode BudgetModeOf(const SolverParams& p) {
    if (p.time_budget_ms > 0.0) {
      return p.episodes > 0 ? BudgetMode::kEpisodesOrTime : BudgetMode::kTime;
    }
    return BudgetMode::kEpisodes;
  }

  static double MsSince(Clock::time_point start) {
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  }

  // Pools are pre-filled with copies of a sampled state and observation, so steady-state
  // Steps overwrite objects that already own their heap storage. The prototypes come from a
  // private generator: they never influence the search.
  void MakePrototypes() {
    Rng prototype_rng(0x70726f746fULL);
    model_.SampleInitialState(prototype_rng, prototype_state_);
    State next = prototype_state_;
    model_.Step(prototype_state_, 0, prototype_rng, next, prototype_observation_);
    scratch_observation_ = prototype_observation_;
    discard_state_ = prototype_state_;
    // Without an episode limit, reserve_slots (n_par + 3 per expected episode, as the planner
    // sets it from the run's budget) says how many episodes to expect; else 10,000.
    const std::size_t expected_without_limit =
        params_.reserve_slots > params_.num_particles
            ? static_cast<std::size_t>(params_.reserve_slots - params_.num_particles) / 3
            : 10000;
    const std::size_t episodes = params_.episodes > 0 ? static_cast<std::size_t>(params_.episodes)
                                                      : expected_without_limit;
    const std::size_t slots = params_.reserve_slots > 0
                                  ? static_cast<std::size_t>(params_.reserve_slots)
                                  : static_cast<std::size_t>(params_.num_particles) + 4 * episodes;
    states_.Reserve(slots, prototype_state_);
    // The observations (one per belief node, often larger than a state) grow with beliefs_:
    // one growth step of beliefs_ is at most one segment of them.
    beliefs_.SetMaxGrowth(internal::SegmentedArray<Observation>::kPerSegment);
    beliefs_.Reserve(slots / 2, BeliefNode{});
    SyncObservations();
    chunks_.Reserve(slots / kChunk);
    SyncChunks();
    actions_.Reserve(episodes + 64);
    root_entries_.reserve(static_cast<std::size_t>(params_.num_particles) * 4);
    root_states_.reserve(static_cast<std::size_t>(params_.num_particles) * 4);
    free_stack_.reserve(1024);
    prototypes_ready_ = true;
  }

  void SyncObservations() {
    if (observations_.size() < beliefs_.size()) {
      observations_.GrowTo(beliefs_.size(), prototype_observation_);
    }
  }
  void SyncChunks() {
    if (chunk_next_.size() < chunks_.num_blocks()) {
      chunk_next_.GrowTo(chunks_.num_blocks(), internal::kNone);
    }
  }
  Observation& ObservationAt(std::int32_t belief) {
    return observations_[static_cast<std::size_t>(belief)];
  }
  Entry& EntryAt(std::int32_t id) { return chunks_.block(id / kChunk)[id % kChunk]; }
  std::int32_t& NextChunk(std::int32_t chunk) {
    return chunk_next_[static_cast<std::size_t>(chunk)];
  }

  std::int32_t AllocateBelief() {
    const std::int32_t id = beliefs_.Allocate(BeliefNode{});
    SyncObservations();
    beliefs_[id] = BeliefNode{};
    return id;
  }

  // Appends a particle (history entry owning `state`) to `belief`.
  std::int32_t NewEntry(std::int32_t belief, std::int32_t state, bool terminal) {
    BeliefNode& node = beliefs_[belief];
    const int slot = node.num_particles % kChunk;
    if (slot == 0) {
      const std::int32_t chunk = chunks_.Allocate();
      SyncChunks();
      NextChunk(chunk) = node.head_chunk;
      node.head_chunk = chunk;
    }
    ++node.num_particles;
    ++live_entries_;
    const std::int32_t id = node.head_chunk * kChunk + slot;
    Entry& entry = EntryAt(id);
    entry = Entry{};
    entry.state = state;
    entry.terminal = terminal ? 1 : 0;
    return id;
  }

  // Calls f(entry_id) for every particle of `belief`.
  template <class F>
  void ForEachEntry(std::int32_t belief, F&& f) {
    const BeliefNode& node = beliefs_[belief];
    if (node.num_particles == 0) return;
    int count = (node.num_particles - 1) % kChunk + 1;  // the head chunk is partly filled
    for (std::int32_t c = node.head_chunk; c != internal::kNone; c = NextChunk(c)) {
      for (int k = 0; k < count; ++k) f(c * kChunk + k);
      count = kChunk;
    }
  }

  // Non-terminal particles of the root: entry ids into root_entries_, states into root_states_.
  void SnapshotRoot(int* terminal) {
    root_entries_.clear();
    root_states_.clear();
    int terminal_count = 0;
    ForEachEntry(root_, [&](std::int32_t e) {
      const Entry& entry = EntryAt(e);
      if (entry.terminal) {
        ++terminal_count;
      } else {
        root_entries_.push_back(e);
        root_states_.push_back(entry.state);
      }
    });
    *terminal = terminal_count;
  }

  // Distance between observations, allowed to stop early above `bound` when the model can.
  double Distance(const Observation& a, const Observation& b, double bound) {
    if constexpr (HasBoundedObservationDistance<Model>) {
      return static_cast<double>(model_.ObservationDistance(a, b, bound));
    } else {
      return static_cast<double>(model_.ObservationDistance(a, b));
    }
  }

  bool Matches(const Observation& a, const Observation& b) {
    if constexpr (HasObservationDistance<Model>) {
      return Distance(a, b, params_.observation_threshold) <= params_.observation_threshold;
    } else {
      return a == b;
    }
  }

  double KeyOf(const Observation& observation) {
    if constexpr (HasObservationKey<Model>) {
      return static_cast<double>(model_.ObservationKey(observation));
    } else {
      return 0.0;
    }
  }

  // The child belief of action `action` of `block` that observation maps to, or kNone: the
  // nearest edge within the threshold (distance models) or the equal one.
  std::int32_t FindChild(std::int32_t block, int action, const Observation& observation,
                         double key) {
    std::int32_t c = actions_.block(block)[action].first_child;
    if constexpr (HasObservationDistance<Model>) {
      std::int32_t best = internal::kNone;
      double best_distance = params_.observation_threshold;
      for (; c != internal::kNone; c = beliefs_[c].next_sibling) {
        if constexpr (HasObservationKey<Model>) {
          if (std::abs(beliefs_[c].key - key) > best_distance) continue;
        }
        const double d = Distance(ObservationAt(c), observation, best_distance);
        if (d <= best_distance && (best == internal::kNone || d < best_distance)) {
          best = c;
          best_distance = d;
          if (d == 0.0) break;
        }
      }
      return best;
    } else {
      for (; c != internal::kNone; c = beliefs_[c].next_sibling) {
        if (ObservationAt(c) == observation) return c;
      }
      return internal::kNone;
    }
  }

  double HeuristicValue(const State& state) {
    if constexpr (HasHeuristic<Model>) {
      return static_cast<double>(model_.Heuristic(state));
    } else {
      return 0.0;
    }
  }

  // Gives the belief node its action nodes; with Model::IsActionAllowed the allowed actions
  // (judged on `state`) are moved to the front of the node's action order.
  void ExpandBelief(std::int32_t belief, const State& state) {
    const std::int32_t block = actions_.Allocate();
    ActionSlot* slots = actions_.block(block);
    for (int a = 0; a < num_actions_; ++a) {
      slots[a] = ActionSlot{};
      slots[a].order = static_cast<std::uint16_t>(a);
    }
    BeliefNode& node = beliefs_[belief];
    node.action_block = block;
    node.allowed = num_actions_;
    if constexpr (HasActionFilter<Model>) {
      int allowed = 0;
      for (int a = 0; a < num_actions_; ++a) {
        if (model_.IsActionAllowed(state, a)) {
          std::swap(slots[allowed].order, slots[a].order);
          ++allowed;
        }
      }
      if (allowed > 0) node.allowed = allowed;  // none allowed: fall back to all actions
    }
  }

  // Untried actions first (uniformly among them: a lazily drawn random permutation), then UCB
  // over the tried ones: argmax Q(b,a) + c sqrt(ln N(b) / N(b,a)), N(b) = sum_a N(b,a).
  int SelectAction(std::int32_t belief, bool* new_action) {
    BeliefNode& node = beliefs_[belief];
    ActionSlot* slots = actions_.block(node.action_block);
    if (node.tried < node.allowed) {
      const int remaining = node.allowed - node.tried;
      const int j =
          node.tried + static_cast<int>(rng_.UniformInt(static_cast<std::uint32_t>(remaining)));
      std::swap(slots[node.tried].order, slots[j].order);
      const int action = slots[node.tried].order;
      ++node.tried;
      ++live_action_nodes_;
      *new_action = true;
      return action;
    }
    *new_action = false;
    if (node.allowed == num_actions_) {
      std::int64_t total = 0;
      for (int a = 0; a < num_actions_; ++a) total += slots[a].visits;
      const double scale = params_.ucb_c * std::sqrt(std::log(static_cast<double>(total)));
      int best = 0;
      double best_score = -std::numeric_limits<double>::infinity();
      for (int a = 0; a < num_actions_; ++a) {
        const double score = slots[a].mean + scale * slots[a].inv_sqrt_visits;
        if (score > best_score) {
          best_score = score;
          best = a;
        }
      }
      return best;
    }
    std::int64_t total = 0;
    for (int k = 0; k < node.allowed; ++k) total += slots[slots[k].order].visits;
    const double scale = params_.ucb_c * std::sqrt(std::log(static_cast<double>(total)));
    int best = slots[0].order;
    double best_score = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < node.allowed; ++k) {
      const ActionSlot& s = slots[slots[k].order];
      const double score = s.mean + scale * s.inv_sqrt_visits;
      if (score > best_score) {
        best_score = score;
        best = slots[k].order;
      }
    }
    return best;
  }

  void RunEpisode() {
    const std::uint32_t pick =
        rng_.UniformInt(static_cast<std::uint32_t>(root_entries_.size()));
    const std::int32_t start = root_entries_[pick];
    std::int32_t entry = start;
    std::int32_t state = root_states_[pick];
    std::int32_t belief = root_;
    int depth = 0;
    double leaf_value = 0.0;
    while (true) {
      if (depth >= params_.max_depth) {
        leaf_value = HeuristicValue(states_[state]);
        break;
      }
      if (beliefs_[belief].action_block == internal::kNone) ExpandBelief(belief, states_[state]);
      bool new_action = false;
      const int action = SelectAction(belief, &new_action);

      // Allocate first: growth may move pool objects, references are taken afterwards.
      const std::int32_t next_state = states_.Allocate(prototype_state_);
      const std::int32_t candidate = AllocateBelief();
      const StepResult step = model_.Step(states_[state], action, rng_, states_[next_state],
                                          ObservationAt(candidate));
      ++model_steps_;

      const std::int32_t block = beliefs_[belief].action_block;
      const double key = KeyOf(ObservationAt(candidate));
      std::int32_t child = FindChild(block, action, ObservationAt(candidate), key);
      if (child == internal::kNone) {
        child = candidate;
        beliefs_[child].key = key;
        ActionSlot& parent = actions_.block(block)[action];
        beliefs_[child].next_sibling = parent.first_child;
        parent.first_child = child;
      } else {
        beliefs_.Release(candidate);
      }
      const std::int32_t next_entry = NewEntry(child, next_state, step.terminal);
      Entry& next = EntryAt(next_entry);
      next.prev = entry;
      next.action_block = block;
      next.action = static_cast<std::uint16_t>(action);
      next.reward = step.reward;
      entry = next_entry;
      state = next_state;
      belief = child;
      ++depth;
      if (step.terminal) {
        leaf_value = 0.0;
        break;
      }
      if (new_action && params_.episode_end == EpisodeEnd::kAfterNewAction) {
        leaf_value = HeuristicValue(states_[state]);
        break;
      }
    }
    Backup(entry, start, leaf_value);
  }

  // Monte Carlo backup along the stored episode from `last` back to `start`:
  // G_k = r_k + gamma G_{k+1}, and every action node on the way averages G_k into its value.
  void Backup(std::int32_t last, std::int32_t start, double leaf_value) {
    double g = leaf_value;
    for (std::int32_t e = last; e != start;) {
      const Entry& entry = EntryAt(e);
      g = entry.reward + params_.discount * g;
      ActionSlot& action = actions_.block(entry.action_block)[entry.action];
      ++action.visits;
      const double n = static_cast<double>(action.visits);
      action.mean += (g - action.mean) / n;
      action.inv_sqrt_visits = static_cast<float>(1.0 / std::sqrt(n));
      e = entry.prev;
    }
  }

  void ReserveAhead() {
    const auto ahead = [](std::size_t peak) { return peak + peak / 4; };
    const auto reserve = [&](auto& pool, std::size_t want, const auto& prototype) {
      if (pool.size() < want)
        pool.EnsureFree(want - static_cast<std::size_t>(pool.live()), prototype);
    };
    reserve(states_, ahead(peak_states_), prototype_state_);
    reserve(beliefs_, ahead(peak_beliefs_), BeliefNode{});
    SyncObservations();
    actions_.Reserve(ahead(peak_action_blocks_));
    chunks_.Reserve(ahead(peak_chunks_));
    SyncChunks();
  }

  // Episodes through the root so far: the sum of its action nodes' visits.
  int RootVisits() const {
    const BeliefNode& root = beliefs_[root_];
    if (root.action_block == internal::kNone) return 0;
    const ActionSlot* slots = actions_.block(root.action_block);
    int visits = 0;
    for (int a = 0; a < num_actions_; ++a) visits += slots[a].visits;
    return visits;
  }

  int BestRootAction() const {
    const BeliefNode& root = beliefs_[root_];
    int best = 0;
    if (root.action_block == internal::kNone) return best;
    const ActionSlot* slots = actions_.block(root.action_block);
    double best_mean = -std::numeric_limits<double>::infinity();
    int best_visits = 0;
    for (int a = 0; a < num_actions_; ++a) {
      const ActionSlot& node = slots[a];
      if (node.visits == 0) continue;
      if (node.mean > best_mean || (node.mean == best_mean && node.visits > best_visits)) {
        best = a;
        best_mean = node.mean;
        best_visits = node.visits;
      }
    }
    return best;
  }

  static State& AddModelParticleThunk(void* context) {
    return static_cast<Solver*>(context)->AddModelParticle();
  }

  State& AddModelParticle() {
    if (model_particle_quota_ <= 0) return discard_state_;
    --model_particle_quota_;
    const std::int32_t s = states_.Allocate(prototype_state_);  // pre-reserved: no growth
    NewEntry(replenish_target_, s, /*terminal=*/false);
    return states_[s];
  }

  void Replenish(std::int32_t child, int action, const Observation& observation,
                 Clock::time_point deadline, UpdateStats* stats) {
    const bool timed = deadline != Clock::time_point::max();
    const int target = params_.num_particles;
    if (beliefs_[child].num_particles >= target) return;
    const auto max_attempts = static_cast<std::int64_t>(
        std::ceil(params_.replenish_attempts_per_particle * static_cast<double>(target)));
    std::int64_t attempts = 0;
    while (!root_states_.empty() && beliefs_[child].num_particles < target &&
           attempts < max_attempts) {
      if (timed && attempts % kDeadlineCheckAttempts == 0 && attempts > 0 &&
          Clock::now() >= deadline) {
        stats->replenish_stopped_by_time = true;
        break;
      }
      ++attempts;
      const std::int32_t source =
          root_states_[rng_.UniformInt(static_cast<std::uint32_t>(root_states_.size()))];
      const std::int32_t s = states_.Allocate(prototype_state_);
      const StepResult step =
          model_.Step(states_[source], action, rng_, states_[s], scratch_observation_);
      if (Matches(scratch_observation_, observation)) {
        NewEntry(child, s, step.terminal);
        ++stats->particles_replenished;
      } else {
        states_.Release(s);
      }
    }
    stats->replenish_attempts = static_cast<int>(attempts);
    const int missing = target - beliefs_[child].num_particles;
    if (missing <= 0) return;
    stats->depleted = true;
    if constexpr (HasMakeParticles<Model>) {
      states_.EnsureFree(static_cast<std::size_t>(missing), prototype_state_);
      replenish_target_ = child;
      model_particle_quota_ = missing;
      ParticleWriter<State> writer(this, &Solver::AddModelParticleThunk);
      const ParticleView<State> previous(states_.items(), root_states_);
      model_.MakeParticles(action, observation, previous, missing, rng_, writer);
      stats->particles_from_model = missing - model_particle_quota_;
      model_particle_quota_ = 0;
    }
  }

  // Frees every subtree below `root` except the subtree of `keep`; `root` itself stays.
  void FreeBelowExcept(std::int32_t root, std::int32_t keep) {
    free_stack_.clear();
    PushChildren(root, keep);
    while (!free_stack_.empty()) {
      const std::int32_t b = free_stack_.back();
      free_stack_.pop_back();
      PushChildren(b, keep);
      FreeNode(b);
    }
  }

  void PushChildren(std::int32_t belief, std::int32_t keep) {
    const BeliefNode& node = beliefs_[belief];
    if (node.action_block == internal::kNone) return;
    const ActionSlot* slots = actions_.block(node.action_block);
    for (int a = 0; a < num_actions_; ++a) {
      for (std::int32_t c = slots[a].first_child; c != internal::kNone;
           c = beliefs_[c].next_sibling) {
        if (c != keep) free_stack_.push_back(c);
      }
    }
  }

  // Frees one belief node: its particles (entries and states), its chunks and its action block
  // (not its children: FreeBelowExcept does those first).
  void FreeNode(std::int32_t b) {
    ForEachEntry(b, [&](std::int32_t e) { states_.Release(EntryAt(e).state); });
    BeliefNode& node = beliefs_[b];
    live_entries_ -= node.num_particles;
    for (std::int32_t c = node.head_chunk; c != internal::kNone; c = NextChunk(c)) {
      chunks_.Release(c);
    }
    if (node.action_block != internal::kNone) {
      live_action_nodes_ -= node.tried;
      actions_.Release(node.action_block);
    }
    beliefs_.Release(b);
  }

  void FillTreeStats(PlanStats* stats) const {
    stats->belief_nodes = beliefs_.live();
    stats->action_nodes = live_action_nodes_;
    stats->entries = live_entries_;
  }

  Model& model_;
  SolverParams params_;
  int num_actions_ = 0;
  Rng rng_;

  internal::SlotPool<State> states_;
  internal::SlotPool<BeliefNode> beliefs_;
  internal::SegmentedArray<Observation> observations_;  // parallel to beliefs_: edge into it
  internal::BlockPool<ActionSlot> actions_;
  internal::BlockPool<Entry> chunks_{kChunk};           // particle chunks of kChunk entries
  internal::SegmentedArray<std::int32_t> chunk_next_;   // next older chunk of the same node

  State prototype_state_{};
  Observation prototype_observation_{};
  Observation scratch_observation_{};
  State discard_state_{};
  bool prototypes_ready_ = false;

  std::int32_t root_ = internal::kNone;
  std::vector<std::int32_t> root_entries_;  // root particles being sampled (entry ids)
  std::vector<std::int32_t> root_states_;   // and their states
  std::vector<std::int32_t> free_stack_;    // scratch of FreeBelowExcept
  int live_action_nodes_ = 0;
  int live_entries_ = 0;
  // The most slots the pools held live at the end of a search (ReserveAhead).
  std::size_t peak_states_ = 0;
  std::size_t peak_beliefs_ = 0;
  std::size_t peak_action_blocks_ = 0;
  std::size_t peak_chunks_ = 0;
  std::int64_t model_steps_ = 0;
  std::int64_t depletion_count_ = 0;
  UpdateStats last_update_;
  std::int32_t replenish_target_ = internal::kNone;
  int model_particle_quota_ = 0;
};

}  // namespace merge::abt
