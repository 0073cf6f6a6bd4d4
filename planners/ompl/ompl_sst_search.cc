// The OMPL side of the "ompl_sst" planner (ompl_sst_internal.h): the state space and its metric,
// the state and control samplers, the goal and the objective of the space-time merge problem,
// SST's set-up and run, and its solution as a plan. Apart from the log level (ompl_sst_planner.cc),
// the only file of the planner that sees OMPL.
#include "planners/ompl/ompl_sst_internal.h"

#include <ompl/base/Goal.h>
#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/control/ControlSampler.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/SpaceInformation.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "planners/common/gaps.h"

namespace merge::ompl_sst_internal {
namespace {

namespace ob = ompl::base;
namespace oc = ompl::control;

// Layout of an OMPL state: SpaceTimeState's members in order.
constexpr int kDimensions = 6;
enum Index { kP = 0, kD = 1, kV = 2, kT = 3, kA = 4, kTheta = 5 };

// Scales of the weighted Euclidean state metric (SST's selection and pruning radii are in these
// units): 5 m along, 0.5 m across, 1 m/s, 1 s, 2 m/s^2, 0.05 rad (~3 deg) count as one.
constexpr double kScale[kDimensions] = {5.0, 0.5, 1.0, 1.0, 2.0, 0.05};

SpaceTimeState FromOmpl(const ob::State* state) {
  const double* x = state->as<ob::RealVectorStateSpace::StateType>()->values;
  return SpaceTimeState{x[kP], x[kD], x[kV], x[kT], x[kA], x[kTheta]};
}

void ToOmpl(const SpaceTimeState& s, ob::State* state) {
  double* x = state->as<ob::RealVectorStateSpace::StateType>()->values;
  x[kP] = s.p;
  x[kD] = s.d;
  x[kV] = s.v;
  x[kT] = s.t;
  x[kA] = s.a;
  x[kTheta] = s.dtheta;
}

EgoControl FromOmpl(const oc::Control* control) {
  const double* u = control->as<oc::RealVectorControlSpace::ControlType>()->values;
  return EgoControl{u[0], u[1]};
}

// (p, d, v, t, a, dtheta) with the weighted metric above (a metric, as GNAT needs).
class SpaceTimeStateSpace : public ob::RealVectorStateSpace {
 public:
  SpaceTimeStateSpace() : ob::RealVectorStateSpace(kDimensions) { setName("SpaceTime"); }

  double distance(const ob::State* a, const ob::State* b) const override {
    const double* x = a->as<StateType>()->values;
    const double* y = b->as<StateType>()->values;
    double sum = 0.0;
    for (int i = 0; i < kDimensions; ++i) {
      const double e = (x[i] - y[i]) / kScale[i];
      sum += e * e;
    }
    return std::sqrt(sum);
  }

  double getMaximumExtent() const override {
    double sum = 0.0;
    for (int i = 0; i < kDimensions; ++i) {
      const double e = (bounds_.high[i] - bounds_.low[i]) / kScale[i];
      sum += e * e;
    }
    return std::sqrt(sum);
  }
};

// A goal state holds its speed for terminal_check_s, so only a speed near the gap's keeps it
// inside the gap: biased samples take v within this of the gap's vehicles' speeds [m/s].
constexpr double kGapSpeedBand = 2.0;
// Biased samples take a within this of 0 (the cost prefers small accelerations) [m/s^2].
constexpr double kGapAccelBand = 1.0;

// Uniform over the reachable set: t uniform, then p and v uniform within their reachable
// intervals at t, d within the corridor, a and dtheta within the limits; with probability
// bias.probability a goal-like state in a reachable gap instead (SampleInGap). Draws from the
// planner's engine only; counts the draws (one per SST iteration).
class ReachableSetSampler : public ob::StateSampler {
 public:
  ReachableSetSampler(const ob::StateSpace* space, std::mt19937_64* engine, const Reach& reach,
                      const GapBias* bias, long* count)
      : ob::StateSampler(space), engine_(engine), reach_(reach), bias_(bias), count_(count) {}

  void sampleUniform(ob::State* state) override {
    ++*count_;
    SpaceTimeState s;
    if (bias_->probability > 0.0 && !bias_->gaps.empty() &&
        Uniform(0.0, 1.0) < bias_->probability && SampleInGap(&s)) {
      ToOmpl(s, state);
      return;
    }
    s.t = Uniform(0.0, reach_.horizon);
    s.p = reach_.start.p + Uniform(reach_.PLow(s.t), reach_.PHigh(s.t));
    s.v = Uniform(reach_.VLow(s.t), reach_.VHigh(s.t));
    s.d = Uniform(reach_.d_low, reach_.d_high);
    s.a = Uniform(reach_.a_min, reach_.a_max);
    s.dtheta = Uniform(-reach_.dtheta_max, reach_.dtheta_max);
    ToOmpl(s, state);
  }

  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    const double* c = near->as<ob::RealVectorStateSpace::StateType>()->values;
    double* x = state->as<ob::RealVectorStateSpace::StateType>()->values;
    for (int i = 0; i < kDimensions; ++i) {
      x[i] = c[i] + Uniform(-distance, distance) * kScale[i];
    }
    space_->enforceBounds(state);
  }

  void sampleGaussian(ob::State* state, const ob::State* mean, double std_dev) override {
    const double* c = mean->as<ob::RealVectorStateSpace::StateType>()->values;
    double* x = state->as<ob::RealVectorStateSpace::StateType>()->values;
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int i = 0; i < kDimensions; ++i) x[i] = c[i] + normal(*engine_) * std_dev * kScale[i];
    space_->enforceBounds(state);
  }

 private:
  double Uniform(double lo, double hi) {
    if (!(hi > lo)) return lo;
    return std::uniform_real_distribution<double>(lo, hi)(*engine_);
  }

  // A state of the goal region's shape (centred, heading straight, no earlier than the goal
  // allows and no earlier than the gap can be reached) inside a reachable gap's window at its t,
  // within the ego's reach; false (the caller samples uniformly) if window and reach do not meet.
  bool SampleInGap(SpaceTimeState* s) {
    const GapBias& bias = *bias_;
    const std::size_t i =
        std::uniform_int_distribution<std::size_t>(0, bias.gaps.size() - 1)(*engine_);
    const Gap& gap = bias.gaps[i];
    const double t_lo = std::min(std::max(bias.times[i], bias.min_plan_duration), reach_.horizon);
    s->t = Uniform(t_lo, reach_.horizon);
    // The longitudinal extent the model adds to a box at each end (PredictedTraffic).
    const auto margin = [&](int index) {
      if (index < 0) return 0.0;
      return bias.margin_lon + bias.margin_lon_growth * s->t +
             bias.time_headway * bias.vehicles[index].v;
    };
    const GapWindow window = WindowAt(bias.vehicles, gap, s->t, bias.ego_length, margin(gap.leader),
                                      margin(gap.follower));
    const double p_lo = std::max(window.lo, reach_.start.p + reach_.PLow(s->t));
    const double p_hi = std::min(window.hi, reach_.start.p + reach_.PHigh(s->t));
    if (!(p_lo <= p_hi)) return false;
    s->p = Uniform(p_lo, p_hi);
    double v_lo = reach_.VLow(s->t);
    double v_hi = reach_.VHigh(s->t);
    double gap_lo = std::numeric_limits<double>::infinity();
    double gap_hi = -std::numeric_limits<double>::infinity();
    for (const int index : {gap.follower, gap.leader}) {
      if (index < 0) continue;
      gap_lo = std::min(gap_lo, bias.vehicles[index].v - kGapSpeedBand);
      gap_hi = std::max(gap_hi, bias.vehicles[index].v + kGapSpeedBand);
    }
    if (std::max(v_lo, gap_lo) <= std::min(v_hi, gap_hi)) {
      v_lo = std::max(v_lo, gap_lo);
      v_hi = std::min(v_hi, gap_hi);
    }
    s->v = Uniform(v_lo, v_hi);
    s->d = Uniform(-bias.lateral_tolerance, bias.lateral_tolerance);
    s->a = Uniform(std::max(reach_.a_min, -kGapAccelBand), std::min(reach_.a_max, kGapAccelBand));
    s->dtheta = Uniform(-bias.dtheta_tolerance, bias.dtheta_tolerance);
    return true;
  }

  std::mt19937_64* engine_;
  Reach reach_;
  const GapBias* bias_;
  long* count_;
};

// Controls (a, change of dtheta) within the limits; each component exactly 0 with probability
// zero_probability (so cruising and holding the heading are representable).
class MixedControlSampler : public oc::ControlSampler {
 public:
  MixedControlSampler(const oc::ControlSpace* space, std::mt19937_64* engine,
                      const VehicleLimits& limits, double max_dtheta_change,
                      double zero_probability)
      : oc::ControlSampler(space),
        engine_(engine),
        limits_(limits),
        max_change_(max_dtheta_change),
        zero_(zero_probability) {}

  void sample(oc::Control* control) override {
    double* u = control->as<oc::RealVectorControlSpace::ControlType>()->values;
    u[0] = Draw(limits_.a_min, limits_.a_max);
    u[1] = Draw(-max_change_, max_change_);
  }

 private:
  double Draw(double lo, double hi) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    if (unit(*engine_) < zero_ && lo <= 0.0 && hi >= 0.0) return 0.0;
    return std::uniform_real_distribution<double>(lo, hi)(*engine_);
  }

  std::mt19937_64* engine_;
  VehicleLimits limits_;
  double max_change_;
  double zero_;
};

class MergeGoal : public ob::Goal {
 public:
  MergeGoal(const ob::SpaceInformationPtr& si, const SpaceTimeMergeProblem* problem)
      : ob::Goal(si), problem_(problem) {}
  bool isSatisfied(const ob::State* state) const override {
    return problem_->InGoal(FromOmpl(state));
  }
  bool isSatisfied(const ob::State* state, double* distance) const override {
    return problem_->InGoal(FromOmpl(state), distance);
  }

 private:
  const SpaceTimeMergeProblem* problem_;
};

class MergeObjective : public ob::OptimizationObjective {
 public:
  MergeObjective(const ob::SpaceInformationPtr& si, const SpaceTimeMergeProblem* problem)
      : ob::OptimizationObjective(si), problem_(problem) {
    description_ = "space-time merge cost";
  }
  ob::Cost stateCost(const ob::State* /*state*/) const override { return identityCost(); }
  ob::Cost motionCost(const ob::State* s1, const ob::State* s2) const override {
    return ob::Cost(problem_->MotionCost(FromOmpl(s1), FromOmpl(s2)));
  }

 private:
  const SpaceTimeMergeProblem* problem_;
};

// SST whose internal RNG is seeded locally (never from OMPL's global seed sequence).
class SeededSst : public oc::SST {
 public:
  SeededSst(const oc::SpaceInformationPtr& si, std::uint_fast32_t seed) : oc::SST(si) {
    rng_.setLocalSeed(seed);
  }
  ~SeededSst() override { FreeWitnessStates(); }
  void clear() override {
    FreeWitnessStates();
    oc::SST::clear();
  }
  double best_cost() const { return prevSolutionCost_.value(); }

 private:
  // OMPL 1.5 (Debian's libompl.so.16): SST::findClosestWitness creates each witness with
  // `new Witness(siC_)`, whose Motion constructor allocates a state and a control, and
  // SST::freeMemory (from clear() and ~SST) deletes the witness without freeing either. Free them
  // here, before SST's own clean-up runs; the pointers are reset so nothing is freed twice.
  void FreeWitnessStates() {
    if (!witnesses_) return;
    std::vector<Motion*> witnesses;
    witnesses_->list(witnesses);
    for (Motion* witness : witnesses) {
      if (witness->state_ != nullptr) si_->freeState(witness->state_);
      if (witness->control_ != nullptr) siC_->freeControl(witness->control_);
      witness->state_ = nullptr;
      witness->control_ = nullptr;
    }
  }
};

// The plan of an SST path (its controls and their durations in whole periods).
std::vector<PlanMotion> PathPlan(const oc::PathControl& path, double period) {
  std::vector<PlanMotion> plan;
  for (std::size_t i = 0; i < path.getControlCount(); ++i) {
    const EgoControl u = FromOmpl(path.getControl(i));
    const int periods = static_cast<int>(std::lround(path.getControlDuration(i) / period));
    plan.push_back(PlanMotion{u.a, u.dtheta, std::max(1, periods)});
  }
  return plan;
}

// The state space: bounded around the reachable set up to the latest end of a motion (t_end),
// its states sampled by ReachableSetSampler from `engine` (the draws counted in *samples).
std::shared_ptr<SpaceTimeStateSpace> MakeStateSpace(const CallContext& call, const Reach& reach,
                                                    const GapBias& bias, std::mt19937_64* engine,
                                                    long* samples) {
  const SpaceTimeState& start = call.start;
  const VehicleLimits& limits = call.limits;
  const double period = call.period;
  const double t_end = call.grid.t_end;
  auto space = std::make_shared<SpaceTimeStateSpace>();
  ob::RealVectorBounds bounds(kDimensions);
  bounds.setLow(kP, start.p - 1.0);
  bounds.setHigh(kP, start.p + reach.PHigh(t_end) + 1.0);
  bounds.setLow(kD, reach.d_low - 0.1);
  bounds.setHigh(kD, reach.d_high + 0.1);
  bounds.setLow(kV, 0.0);
  bounds.setHigh(kV, reach.v_max + 0.1);
  bounds.setLow(kT, 0.0);
  bounds.setHigh(kT, t_end + period);
  bounds.setLow(kA, std::min(limits.a_min, start.a));
  bounds.setHigh(kA, std::max(limits.a_max, start.a));
  bounds.setLow(kTheta, std::min(-limits.dtheta_max, start.dtheta));
  bounds.setHigh(kTheta, std::max(limits.dtheta_max, start.dtheta));
  space->setBounds(bounds);
  space->setStateSamplerAllocator(
      [engine, reach = &reach, bias = &bias, samples](const ob::StateSpace* s) {
        return std::make_shared<ReachableSetSampler>(s, engine, *reach, bias, samples);
      });
  return space;
}

// The control space: (a, change of dtheta) within the limits, sampled by MixedControlSampler
// from `engine`.
std::shared_ptr<oc::RealVectorControlSpace> MakeControlSpace(
    const std::shared_ptr<SpaceTimeStateSpace>& space, const VehicleLimits& limits,
    const OmplSstParams& params, std::mt19937_64* engine) {
  const SpaceTimeMergeParams& model = params.model;
  auto controls = std::make_shared<oc::RealVectorControlSpace>(space, 2);
  ob::RealVectorBounds control_bounds(2);
  control_bounds.setLow(0, limits.a_min);
  control_bounds.setHigh(0, limits.a_max);
  control_bounds.setLow(1, -model.max_dtheta_change);
  control_bounds.setHigh(1, model.max_dtheta_change);
  controls->setBounds(control_bounds);
  controls->setControlSamplerAllocator(
      [engine, limits = &limits, params = &params](const oc::ControlSpace* c) {
        return std::make_shared<MixedControlSampler>(
            c, engine, *limits, params->model.max_dtheta_change, params->zero_control_probability);
      });
  return controls;
}

// The space information: a control (a, change of dtheta) held for whole control periods,
// propagated by call.problem (the propagations counted in *propagations); a state is valid inside
// the bounds and valid for call.problem.
oc::SpaceInformationPtr MakeSpaceInformation(
    const std::shared_ptr<SpaceTimeStateSpace>& space,
    const std::shared_ptr<oc::RealVectorControlSpace>& controls, const CallContext& call,
    long* propagations) {
  auto si = std::make_shared<oc::SpaceInformation>(space, controls);
  si->setStatePropagator(
      [&problem = call.problem, propagations, &limits = call.limits](
          const ob::State* from, const oc::Control* control, double duration, ob::State* to) {
        ++*propagations;
        const SpaceTimeState state = FromOmpl(from);
        const EgoControl u = FromOmpl(control);  // (a, change of dtheta)
        const std::optional<SpaceTimeState> next = problem.Advance(
            state, EgoControl{u.a, NextDtheta(state.dtheta, u.dtheta, limits)}, duration);
        if (next) {
          ToOmpl(*next, to);
        } else {
          // An invalid state within the period: mark the result invalid (t = inf is out of bounds).
          SpaceTimeState invalid = state;
          invalid.t = std::numeric_limits<double>::infinity();
          ToOmpl(invalid, to);
        }
      });
  const ob::StateSpace* raw_space = space.get();
  si->setStateValidityChecker([raw_space, &problem = call.problem](const ob::State* state) {
    return raw_space->satisfiesBounds(state) && problem.IsValid(FromOmpl(state));
  });
  si->setPropagationStepSize(call.period);
  si->setMinMaxControlDuration(1, call.grid.max_periods);
  si->setup();
  return si;
}

// The problem definition: the start, the goal region (MergeGoal) and the cost (MergeObjective)
// of call.problem.
ob::ProblemDefinitionPtr MakeProblemDefinition(const oc::SpaceInformationPtr& si,
                                               const std::shared_ptr<SpaceTimeStateSpace>& space,
                                               const CallContext& call) {
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  {
    ob::ScopedState<> start_state(space);
    ToOmpl(call.start, start_state.get());
    pdef->addStartState(start_state);
  }
  pdef->setGoal(std::make_shared<MergeGoal>(si, &call.problem));
  pdef->setOptimizationObjective(std::make_shared<MergeObjective>(si, &call.problem));
  return pdef;
}

// SST's plan (exact), or its node nearest to the goal replayed (approximate; for the fallback
// only). Stat "sst_cost".
SstOutcome ExtractSolution(const ob::PlannerStatus& status, const ob::ProblemDefinition& pdef,
                           const SeededSst& sst, const CallContext& call, Stats* stats) {
  const double period = call.period;
  SstOutcome outcome;
  if (status == ob::PlannerStatus::EXACT_SOLUTION && pdef.hasExactSolution()) {
    std::vector<PlanMotion> plan = PathPlan(*pdef.getSolutionPath()->as<oc::PathControl>(), period);
    if (!plan.empty()) {
      outcome.plan = std::move(plan);
      outcome.cost = sst.best_cost();
      (*stats)["sst_cost"] = outcome.cost;
    }
  } else if (status == ob::PlannerStatus::APPROXIMATE_SOLUTION && pdef.getSolutionPath()) {
    const std::vector<PlanMotion> plan =
        PathPlan(*pdef.getSolutionPath()->as<oc::PathControl>(), period);
    if (!plan.empty()) {
      outcome.approximate =
          ReplayPlan(call.problem, call.start, plan, period, /*stop_at_goal=*/false);
    }
  }
  return outcome;
}

}  // namespace

SstOutcome RunSst(const CallContext& call, const Reach& reach, const GapBias& bias,
                  const OmplSstParams& params, std::chrono::steady_clock::time_point call_start,
                  const PlanningBudget& budget, std::mt19937_64* engine, Stats* stats) {
  long samples = 0;
  long propagations = 0;
  const std::shared_ptr<SpaceTimeStateSpace> space =
      MakeStateSpace(call, reach, bias, engine, &samples);
  const std::shared_ptr<oc::RealVectorControlSpace> controls =
      MakeControlSpace(space, call.limits, params, engine);
  const oc::SpaceInformationPtr si = MakeSpaceInformation(space, controls, call, &propagations);
  const ob::ProblemDefinitionPtr pdef = MakeProblemDefinition(si, space, call);

  const std::uint_fast32_t sst_seed = static_cast<std::uint_fast32_t>((*engine)() & 0xffffffffu);
  SeededSst sst(si, sst_seed);
  sst.setProblemDefinition(pdef);
  sst.setSelectionRadius(params.selection_radius);
  sst.setPruningRadius(params.pruning_radius);
  sst.setup();
  // The search gets what is left of budget_fraction after everything above (seeds included).
  const double spent =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - call_start).count();
  const double seconds = std::max(0.0, params.budget_fraction * budget.time_ms * 1e-3 - spent);
  const long max_iterations = params.max_iterations;
  // The state space's default projection draws magic::PROJECTION_EXTENTS_SAMPLES (100) states
  // from the sampler at setup to size its cells; they are not SST iterations (counted, a cap of
  // at most 100 ran no iteration at all).
  samples = 0;
  const ob::PlannerTerminationCondition ptc =
      ob::plannerOrTerminationCondition(ob::timedPlannerTerminationCondition(seconds),
                                        ob::PlannerTerminationCondition([&samples, max_iterations] {
                                          return samples >= max_iterations;
                                        }));
  const ob::PlannerStatus status = sst.solve(ptc);
  (*stats)["nodes_sampled"] = static_cast<double>(samples);
  (*stats)["propagations"] = static_cast<double>(propagations);
  (*stats)["time_limited"] = samples < max_iterations ? 1.0 : 0.0;

  SstOutcome outcome = ExtractSolution(status, *pdef, sst, call, stats);
  (*stats)["solution_found"] = outcome.plan ? 1.0 : 0.0;
  return outcome;
}

}  // namespace merge::ompl_sst_internal
