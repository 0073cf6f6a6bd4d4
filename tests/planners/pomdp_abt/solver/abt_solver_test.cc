// Unit tests of the generic ABT solver on small models whose answers are known in closed form,
// plus Tiger (Kaelbling et al. 1998) as the behavioural smoke test.

#include "planners/pomdp_abt/solver/abt_solver.h"

#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "planners/pomdp_abt/solver/examples/rock_sample_model.h"
#include "planners/pomdp_abt/solver/examples/simulation.h"
#include "planners/pomdp_abt/solver/examples/tag_model.h"
#include "planners/pomdp_abt/solver/examples/tiger_model.h"

namespace merge::abt {
namespace {

using examples::TigerModel;

// One action, one observation, reward 1 per step, heuristic 8: every episode's return is
// known in closed form.
struct ChainModel {
  using State = int;
  using Observation = int;
  int NumActions() const { return 1; }
  void SampleInitialState(Rng& /*rng*/, State& state) { state = 0; }
  StepResult Step(const State& state, int /*action*/, Rng& /*rng*/, State& next,
                  Observation& observation) {
    next = state + 1;
    observation = 0;
    return {1.0, false};
  }
  double Heuristic(const State& /*state*/) { return 8.0; }
};

// Continuous observations without operator==: the next state and its observation are 0.0 or
// 1.0 with equal probability; observations are matched by |a - b|.
struct TwoValueModel {
  using State = double;
  struct Observation {
    double z = 0.0;
  };
  int NumActions() const { return 2; }
  void SampleInitialState(Rng& /*rng*/, State& state) { state = 0.5; }
  StepResult Step(const State& /*state*/, int action, Rng& rng, State& next,
                  Observation& observation) {
    next = static_cast<double>(rng.UniformInt(2));
    observation.z = next;
    return {action == 0 ? 1.0 : 0.0, false};
  }
  double ObservationDistance(const Observation& a, const Observation& b) {
    return std::abs(a.z - b.z);
  }
};

// Tiger without the MakeParticles hook.
struct TigerWithoutHook {
  using State = TigerModel::State;
  using Observation = TigerModel::Observation;
  TigerModel tiger;
  int NumActions() const { return tiger.NumActions(); }
  void SampleInitialState(Rng& rng, State& state) { tiger.SampleInitialState(rng, state); }
  StepResult Step(const State& state, int action, Rng& rng, State& next, Observation& o) {
    return tiger.Step(state, action, rng, next, o);
  }
};

static_assert(AbtModel<ChainModel> && HasHeuristic<ChainModel>);
static_assert(!HasObservationDistance<ChainModel> && !HasMakeParticles<ChainModel>);
static_assert(HasObservationDistance<TwoValueModel> && !HasHeuristic<TwoValueModel>);
static_assert(HasMakeParticles<TigerModel> && !HasMakeParticles<TigerWithoutHook>);
static_assert(HasActionFilter<examples::RockSampleModel> && !HasActionFilter<TigerModel>);

SolverParams ChainParams(EpisodeEnd episode_end) {
  SolverParams params;
  params.episodes = 5;
  params.max_depth = 3;
  params.discount = 0.5;
  params.num_particles = 1;
  params.ucb_c = 1.0;
  params.episode_end = episode_end;
  return params;
}

TEST(SolverParamsTest, DefaultsAreTable1AndValid) {
  const SolverParams params;
  EXPECT_EQ(params.episodes, 10000);
  EXPECT_EQ(params.max_depth, 10);
  EXPECT_EQ(params.num_particles, 1000);
  EXPECT_DOUBLE_EQ(params.ucb_c, 200000.0);
  EXPECT_DOUBLE_EQ(params.discount, 1.0);
  std::string error;
  EXPECT_TRUE(params.IsValid(&error)) << error;
}

TEST(SolverParamsTest, InvalidValuesAreNamed) {
  struct Case {
    SolverParams params;
    std::string field;
  };
  std::vector<Case> cases(7);
  cases[0].params.discount = 0.0;
  cases[0].field = "discount";
  cases[1].params.discount = 1.5;
  cases[1].field = "discount";
  cases[2].params.max_depth = 0;
  cases[2].field = "max_depth";
  cases[3].params.num_particles = 0;
  cases[3].field = "num_particles";
  cases[4].params.episodes = 0;
  cases[4].field = "never stop";
  cases[5].params.ucb_c = -1.0;
  cases[5].field = "ucb_c";
  cases[6].params.observation_threshold = -0.1;
  cases[6].field = "observation_threshold";
  for (const Case& c : cases) {
    std::string error;
    EXPECT_FALSE(c.params.IsValid(&error)) << c.field;
    EXPECT_THAT(error, ::testing::HasSubstr(c.field));
  }
  ChainModel model;
  SolverParams bad;
  bad.max_depth = -3;
  EXPECT_THROW(Solver<ChainModel>(model, bad), std::invalid_argument);
}

TEST(AbtSolverTest, MisuseIsReportedAtTheCall) {
  ChainModel model;
  Solver<ChainModel> solver(model, ChainParams(EpisodeEnd::kAtDepth));
  EXPECT_THROW(solver.Plan(), std::logic_error);
  EXPECT_THROW(solver.Update(0, 0), std::logic_error);
  EXPECT_EQ(solver.RootParticleCount(), 0);
  solver.Reset(1);
  EXPECT_THROW(solver.Update(1, 0), std::invalid_argument);
  EXPECT_THROW(solver.Update(-1, 0), std::invalid_argument);
}

TEST(AbtSolverTest, BackupAfterNewActionMatchesClosedForm) {
  // Episode i of a single-action chain reaches depth min(i, 3): returns 1 + 0.5 * 8 = 5,
  // 1 + 0.5 + 0.25 * 8 = 3.5, then 1 + 0.5 + 0.25 + 0.125 * 8 = 2.75 three times.
  ChainModel model;
  Solver<ChainModel> solver(model, ChainParams(EpisodeEnd::kAfterNewAction));
  solver.Reset(1);
  const PlanResult plan = solver.Plan();
  ASSERT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_EQ(plan.action, 0);
  EXPECT_EQ(plan.stats.episodes, 5);
  EXPECT_EQ(plan.stats.model_steps, 1 + 2 + 3 + 3 + 3);
  EXPECT_EQ(plan.stats.action_visits, 5);
  EXPECT_NEAR(plan.stats.action_value, (5.0 + 3.5 + 3 * 2.75) / 5.0, 1e-12);
  EXPECT_EQ(plan.stats.belief_nodes, 4);  // root and one node per depth
  EXPECT_EQ(plan.stats.action_nodes, 3);
  EXPECT_EQ(plan.stats.entries, 1 + 12);  // the initial particle and one per step
}

TEST(AbtSolverTest, BackupAtDepthMatchesClosedForm) {
  ChainModel model;
  Solver<ChainModel> solver(model, ChainParams(EpisodeEnd::kAtDepth));
  solver.Reset(1);
  const PlanResult plan = solver.Plan();
  EXPECT_EQ(plan.stats.model_steps, 5 * 3);
  EXPECT_NEAR(plan.stats.action_value, 2.75, 1e-12);
}

TEST(AbtSolverTest, ObservationsMapToTheNearestEdgeWithinTheThreshold) {
  TwoValueModel model;
  SolverParams params;
  params.episodes = 200;
  params.max_depth = 3;
  params.num_particles = 50;
  params.ucb_c = 1.0;
  params.discount = 0.9;
  params.observation_threshold = 0.6;
  struct Case {
    double z;
    double expected_state;
  };
  for (const Case c : {Case{0.55, 1.0}, Case{0.45, 0.0}, Case{1.2, 1.0}}) {
    Solver<TwoValueModel> solver(model, params);
    solver.Reset(7);
    ASSERT_EQ(solver.Plan().status, PlanStatus::kOk);
    // Only the two observations 0.0 and 1.0 exist below each action.
    const UpdateResult update = solver.Update(0, TwoValueModel::Observation{c.z});
    EXPECT_TRUE(update.stats.observation_in_tree) << c.z;
    const ParticleView<double> particles = solver.RootParticles();
    ASSERT_GT(particles.size(), 0);
    for (int i = 0; i < particles.size(); ++i) EXPECT_EQ(particles[i], c.expected_state) << c.z;
  }
}

TEST(AbtSolverTest, ObservationBeyondThresholdWithoutHookEmptiesTheBelief) {
  TwoValueModel model;
  SolverParams params;
  params.episodes = 100;
  params.max_depth = 3;
  params.num_particles = 50;
  params.observation_threshold = 0.4;
  params.replenish_attempts_per_particle = 3.0;
  Solver<TwoValueModel> solver(model, params);
  solver.Reset(3);
  ASSERT_EQ(solver.Plan().status, PlanStatus::kOk);
  const UpdateResult update = solver.Update(1, TwoValueModel::Observation{0.5});
  EXPECT_FALSE(update.stats.observation_in_tree);
  EXPECT_EQ(update.stats.replenish_attempts, 150);  // the cap: 3 * n_par
  EXPECT_EQ(update.stats.particles_replenished, 0);
  EXPECT_TRUE(update.stats.depleted);
  EXPECT_EQ(update.status, UpdateStatus::kEmptyBelief);
  const PlanResult plan = solver.Plan();
  EXPECT_EQ(plan.status, PlanStatus::kEmptyBelief);
  EXPECT_EQ(plan.stats.depletion_count, 1);
}

SolverParams TigerParams(int episodes) {
  SolverParams params;
  params.episodes = episodes;
  params.max_depth = 20;
  params.ucb_c = 100.0;
  params.discount = 0.95;
  params.num_particles = 1000;
  return params;
}

TEST(AbtSolverTest, TigerListensFirstAndOpensTheSafeDoor) {
  TigerModel model;
  Solver<TigerModel> solver(model, TigerParams(2000));
  int correct = 0;
  int opened = 0;
  constexpr int kRuns = 100;
  for (int run = 0; run < kRuns; ++run) {
    const examples::RunStats stats = examples::SimulateRun(model, solver, 11, run, 50);
    ASSERT_FALSE(stats.actions.empty());
    EXPECT_EQ(stats.actions.front(), TigerModel::kListen) << "run " << run;
    if (!stats.reached_terminal) continue;
    ++opened;
    // The last action opened a door; a positive final reward means the safe one.
    const double final_reward =
        stats.total_reward - (stats.steps - 1) * model.params().listen_reward;
    if (final_reward > 0.0) ++correct;
  }
  EXPECT_GE(opened, kRuns * 95 / 100);
  EXPECT_GE(correct, opened * 85 / 100) << correct << " of " << opened;
}

TEST(AbtSolverTest, TreeIsReusedAfterTheRealObservation) {
  TigerModel model;
  Solver<TigerModel> solver(model, TigerParams(4000));
  solver.Reset(5);
  const PlanResult plan = solver.Plan();
  ASSERT_EQ(plan.action, TigerModel::kListen);
  const int nodes_before = solver.BeliefNodeCount();
  const UpdateResult update = solver.Update(TigerModel::kListen, TigerModel::kLeft);
  EXPECT_TRUE(update.stats.observation_in_tree);
  EXPECT_GE(update.stats.particles_before, 1000);  // most episodes listened first
  EXPECT_EQ(update.stats.particles_replenished, 0);
  EXPECT_LT(solver.BeliefNodeCount(), nodes_before);
  // The subtree's statistics survive: the new root already has tried actions.
  EXPECT_GT(solver.RootActionValue(TigerModel::kListen).visits, 0);
  // The posterior after hearing the tiger on the left once is P(left) = 0.85.
  const ParticleView<int> particles = solver.RootParticles();
  int left = 0;
  for (int i = 0; i < particles.size(); ++i) left += particles[i] == TigerModel::kLeft ? 1 : 0;
  EXPECT_NEAR(static_cast<double>(left) / particles.size(), 0.85, 0.05);
}

TEST(AbtSolverTest, SmallBeliefIsReplenishedByRejectionSampling) {
  TigerModel model;
  Solver<TigerModel> solver(model, TigerParams(40));
  solver.Reset(9);
  solver.Plan();
  const UpdateResult update = solver.Update(TigerModel::kListen, TigerModel::kRight);
  ASSERT_LT(update.stats.particles_before, 1000);
  EXPECT_EQ(update.stats.particles_replenished, 1000 - update.stats.particles_before);
  EXPECT_FALSE(update.stats.depleted);
  EXPECT_EQ(update.stats.root_particles, 1000);
  EXPECT_EQ(solver.RootParticleCount(), 1000);
  const ParticleView<int> particles = solver.RootParticles();
  int right = 0;
  for (int i = 0; i < particles.size(); ++i) right += particles[i] == TigerModel::kRight ? 1 : 0;
  EXPECT_NEAR(static_cast<double>(right) / particles.size(), 0.85, 0.05);
}

TEST(AbtSolverTest, ImpossibleObservationIsCappedCountedAndFilledByTheModel) {
  TigerModel model;
  SolverParams params = TigerParams(200);
  params.replenish_attempts_per_particle = 2.0;
  Solver<TigerModel> solver(model, params);
  solver.Reset(4);
  solver.Plan();
  // Listening never "observes" kNoObservation: rejection sampling cannot succeed.
  const UpdateResult update = solver.Update(TigerModel::kListen, TigerModel::kNoObservation);
  EXPECT_FALSE(update.stats.observation_in_tree);
  EXPECT_EQ(update.stats.replenish_attempts, 2000);
  EXPECT_EQ(update.stats.particles_replenished, 0);
  EXPECT_TRUE(update.stats.depleted);
  EXPECT_EQ(update.stats.particles_from_model, 1000);
  EXPECT_EQ(update.stats.root_particles, 1000);
  EXPECT_EQ(update.status, UpdateStatus::kOk);
  const PlanResult plan = solver.Plan();
  EXPECT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_EQ(plan.stats.depletion_count, 1);
  EXPECT_TRUE(plan.stats.last_update.depleted);
  EXPECT_EQ(plan.stats.root_particles, 1000);
}

TEST(AbtSolverTest, TerminalBeliefIsReported) {
  TigerModel model;
  Solver<TigerModel> solver(model, TigerParams(200));
  solver.Reset(2);
  solver.Plan();
  solver.Update(TigerModel::kOpenLeft, TigerModel::kNoObservation);
  EXPECT_EQ(solver.Plan().status, PlanStatus::kTerminalBelief);
}

TEST(AbtSolverTest, EmptyBeliefWithoutHookIsReported) {
  TigerWithoutHook model;
  Solver<TigerWithoutHook> solver(model, TigerParams(200));
  solver.Reset(2);
  solver.Plan();
  const UpdateResult update = solver.Update(TigerModel::kListen, TigerModel::kNoObservation);
  EXPECT_TRUE(update.stats.depleted);
  EXPECT_EQ(update.status, UpdateStatus::kEmptyBelief);
  EXPECT_EQ(solver.Plan().status, PlanStatus::kEmptyBelief);
}

TEST(AbtSolverTest, DisallowedActionsAreNeverTried) {
  examples::RockSampleModel model;
  SolverParams params;
  params.episodes = 3000;
  params.max_depth = 30;
  params.ucb_c = 5.0;
  params.discount = 0.95;
  Solver<examples::RockSampleModel> solver(model, params);
  solver.Reset(1);
  solver.Plan();
  // At the start cell (0, 3): no moving west and no rock to sample.
  EXPECT_EQ(solver.RootActionValue(examples::RockSampleModel::kWest).visits, 0);
  EXPECT_EQ(solver.RootActionValue(examples::RockSampleModel::kSample).visits, 0);
  for (int a : {0, 1, 2, 5, 6, 7, 8, 9, 10, 11, 12}) {
    EXPECT_GT(solver.RootActionValue(a).visits, 0) << a;
  }
}

std::vector<PlanStats> TagTrace(std::uint64_t seed) {
  examples::TagModel model;
  SolverParams params;
  params.episodes = 3000;
  params.max_depth = 90;
  params.ucb_c = 10.0;
  params.discount = 0.95;
  params.num_particles = 2000;
  Solver<examples::TagModel> solver(model, params);
  solver.Reset(Rng(seed));
  Rng world(seed + 1000);
  examples::TagModel::State state;
  examples::TagModel::State next;
  int observation = 0;
  model.SampleInitialState(world, state);
  std::vector<PlanStats> trace;
  for (int t = 0; t < 6; ++t) {
    const PlanResult plan = solver.Plan();
    trace.push_back(plan.stats);
    const StepResult step = model.Step(state, plan.action, world, next, observation);
    state = next;
    if (step.terminal) break;
    solver.Update(plan.action, observation);
  }
  return trace;
}

TEST(AbtSolverTest, SameSeedGivesTheSameActionsAndTrees) {
  const std::vector<PlanStats> a = TagTrace(21);
  const std::vector<PlanStats> b = TagTrace(21);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t t = 0; t < a.size(); ++t) {
    EXPECT_EQ(a[t].action, b[t].action) << t;
    EXPECT_EQ(a[t].action_value, b[t].action_value) << t;
    EXPECT_EQ(a[t].belief_nodes, b[t].belief_nodes) << t;
    EXPECT_EQ(a[t].entries, b[t].entries) << t;
    EXPECT_EQ(a[t].root_particles, b[t].root_particles) << t;
  }
  const std::vector<PlanStats> c = TagTrace(22);
  bool differs = c.size() != a.size();
  for (std::size_t t = 0; t < std::min(a.size(), c.size()); ++t) {
    differs = differs || a[t].entries != c[t].entries || a[t].action_value != c[t].action_value;
  }
  EXPECT_TRUE(differs);
}

TEST(AbtSolverTest, TimeBudgetStopsThePlanningStep) {
  examples::TagModel model;
  SolverParams params;
  params.episodes = 0;
  params.time_budget_ms = 30.0;
  params.max_depth = 90;
  params.ucb_c = 10.0;
  params.discount = 0.95;
  Solver<examples::TagModel> solver(model, params);
  solver.Reset(3);
  const PlanResult plan = solver.Plan();
  EXPECT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_EQ(plan.stats.budget_mode, BudgetMode::kTime);
  EXPECT_EQ(plan.stats.stop_reason, StopReason::kTime);
  EXPECT_GT(plan.stats.episodes, 0);
  EXPECT_GE(plan.stats.elapsed_ms, 30.0);
  EXPECT_LT(plan.stats.elapsed_ms, 30.0 + 250.0);  // one episode past the deadline, at most
  EXPECT_EQ(PlanStats::kBudgetClock, "std::chrono::steady_clock");
}

TEST(AbtSolverTest, EpisodeLimitWinsOverALongTimeBudget) {
  examples::TagModel model;
  SolverParams params;
  params.episodes = 500;
  params.time_budget_ms = 60000.0;
  params.max_depth = 90;
  params.ucb_c = 10.0;
  params.discount = 0.95;
  Solver<examples::TagModel> solver(model, params);
  solver.Reset(3);
  const PlanResult plan = solver.Plan();
  EXPECT_EQ(plan.stats.budget_mode, BudgetMode::kEpisodesOrTime);
  EXPECT_EQ(plan.stats.stop_reason, StopReason::kEpisodes);
  EXPECT_EQ(plan.stats.episodes, 500);
}

TEST(AbtSolverTest, ResetDiscardsTheTree) {
  examples::TagModel model;
  SolverParams params;
  params.episodes = 1000;
  params.max_depth = 90;
  params.ucb_c = 10.0;
  params.discount = 0.95;
  params.num_particles = 500;
  Solver<examples::TagModel> solver(model, params);
  solver.Reset(8);
  const PlanResult first = solver.Plan();
  solver.Update(first.action, 0);
  solver.Plan();
  solver.Reset(8);
  EXPECT_EQ(solver.BeliefNodeCount(), 1);
  EXPECT_EQ(solver.EntryCount(), 500);
  const PlanResult again = solver.Plan();
  EXPECT_EQ(again.action, first.action);
  EXPECT_EQ(again.stats.action_value, first.stats.action_value);
  EXPECT_EQ(again.stats.entries, first.stats.entries);
}

TEST(AbtSolverTest, ReusedEpisodesCountTowardsTheLimitWhenAsked) {
  for (const bool include : {false, true}) {
    TigerModel model;
    SolverParams params = TigerParams(4000);
    params.episodes_include_reused = include;
    Solver<TigerModel> solver(model, params);
    solver.Reset(5);
    ASSERT_EQ(solver.Plan().stats.reused_episodes, 0);
    ASSERT_TRUE(solver.Update(TigerModel::kListen, TigerModel::kLeft).stats.observation_in_tree);
    const PlanResult plan = solver.Plan();
    ASSERT_EQ(plan.status, PlanStatus::kOk);
    EXPECT_GT(plan.stats.reused_episodes, 100) << include;
    EXPECT_EQ(plan.stats.episodes, include ? 4000 - plan.stats.reused_episodes : 4000) << include;
  }
}

// ---- Deadlines: the caller's clock for the whole planning call ----------------------------

TEST(AbtSolverTest, PlanStopsAtTheCallersDeadline) {
  TigerModel model;
  SolverParams params = TigerParams(0);  // no episode limit ...
  params.time_budget_ms = 10000.0;       // ... and a time budget far beyond the deadline
  Solver<TigerModel> solver(model, params);
  solver.Reset(3);
  const auto start = std::chrono::steady_clock::now();
  const PlanResult plan = solver.Plan(start + std::chrono::milliseconds(20));
  const double elapsed =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(plan.status, PlanStatus::kOk);
  EXPECT_EQ(plan.stats.stop_reason, StopReason::kTime);
  EXPECT_GT(plan.stats.episodes, 0);
  EXPECT_GE(elapsed, 20.0);
  EXPECT_LT(elapsed, 10000.0);
  // A deadline already passed still runs at least one episode and returns an action.
  const PlanResult late = solver.Plan(start);
  EXPECT_EQ(late.status, PlanStatus::kOk);
  EXPECT_GE(late.stats.episodes, 1);
  EXPECT_LE(late.stats.episodes, Solver<TigerModel>::kDeadlineCheckEpisodes);
}

TEST(AbtSolverTest, UpdatePastItsDeadlineFillsTheBeliefFromTheModel) {
  TigerModel model;
  SolverParams params = TigerParams(200);
  params.replenish_attempts_per_particle = 1000.0;  // the attempts would never end it
  Solver<TigerModel> solver(model, params);
  solver.Reset(4);
  solver.Plan();
  // An impossible observation with a deadline already passed: rejection sampling stops at its
  // first clock read, the model's particles fill the root.
  const UpdateResult update = solver.Update(TigerModel::kListen, TigerModel::kNoObservation,
                                            std::chrono::steady_clock::now());
  EXPECT_TRUE(update.stats.replenish_stopped_by_time);
  EXPECT_EQ(update.stats.replenish_attempts, Solver<TigerModel>::kDeadlineCheckAttempts);
  EXPECT_TRUE(update.stats.depleted);
  EXPECT_EQ(update.stats.root_particles, 1000);
  EXPECT_EQ(update.status, UpdateStatus::kOk);
}

// ---- The generator's normal deviates (ziggurat) ----------------------------------------------

TEST(RngTest, GaussianHasTheStandardNormalsMomentsAndTails) {
  Rng rng(12345);
  constexpr int kSamples = 2000000;
  double sum = 0.0, sum2 = 0.0, sum4 = 0.0;
  int beyond_1 = 0, beyond_2 = 0, beyond_3 = 0, beyond_r = 0, negative = 0;
  for (int i = 0; i < kSamples; ++i) {
    const double x = rng.Gaussian();
    ASSERT_TRUE(std::isfinite(x));
    sum += x;
    sum2 += x * x;
    sum4 += x * x * x * x;
    const double a = std::abs(x);
    beyond_1 += a > 1.0;
    beyond_2 += a > 2.0;
    beyond_3 += a > 3.0;
    beyond_r += a > internal::ZigguratTables::kR;  // drawn by the tail method
    negative += x < 0.0;
  }
  const double n = kSamples;
  EXPECT_NEAR(sum / n, 0.0, 0.003);
  EXPECT_NEAR(sum2 / n, 1.0, 0.005);
  EXPECT_NEAR(sum4 / n, 3.0, 0.03);
  EXPECT_NEAR(negative / n, 0.5, 0.002);
  // Two-sided tail probabilities of N(0, 1); 6 standard errors of a binomial count.
  const auto expect_tail = [&](int count, double p) {
    EXPECT_NEAR(count / n, p, 6.0 * std::sqrt(p * (1.0 - p) / n)) << "P(|x| > .) = " << p;
  };
  expect_tail(beyond_1, 0.31731050786);
  expect_tail(beyond_2, 0.04550026390);
  expect_tail(beyond_3, 0.00269979606);
  expect_tail(beyond_r, 0.00057611);  // 2 (1 - Phi(3.4426))
}

}  // namespace
}  // namespace merge::abt
