#include "planners/ompl/ompl_sst_planner.h"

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
#include <ompl/util/Console.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>

#include "planners/common/gaps.h"
#include "planners/common/rollout.h"
#include "planners/registry.h"

namespace merge {
namespace {

namespace ob = ompl::base;
namespace oc = ompl::control;

// Layout of an OMPL state: SpaceTimeState's members in order.
constexpr int kDimensions = 6;
enum Index { kP = 0, kD = 1, kV = 2, kT = 3, kA = 4, kTheta = 5 };

// Scales of the weighted Euclidean state metric (SST's selection and pruning radii are in these
// units): 5 m along, 0.5 m across, 1 m/s, 1 s, 2 m/s^2, 0.05 rad (~3 deg) count as one.
constexpr double kScale[kDimensions] = {5.0, 0.5, 1.0, 1.0, 2.0, 0.05};

bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = "OmplSstParams: " + message;
  return false;
}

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

// Where the search may go: times, speeds and positions reachable from the start under the limits.
struct Reach {
  SpaceTimeState start;
  double a_min = -4.0;
  double a_max = 2.0;
  double v_max = 33.3;
  double dtheta_max = 0.0873;
  double d_low = -5.0;
  double d_high = 2.0;
  double horizon = 10.0;

  double VLow(double t) const { return std::max(0.0, start.v + a_min * t); }
  double VHigh(double t) const { return std::max(VLow(t), std::min(v_max, start.v + a_max * t)); }
  // Travel [m] braking as hard as allowed (to a stop) and accelerating up to v_max.
  double PLow(double t) const {
    const double v0 = start.v;
    if (v0 + a_min * t >= 0.0) return v0 * t + 0.5 * a_min * t * t;
    return v0 * v0 / (2.0 * -a_min);
  }
  double PHigh(double t) const {
    const double v0 = start.v;
    if (v0 >= v_max) return v0 * t;
    const double t1 = (v_max - v0) / a_max;
    if (t <= t1) return v0 * t + 0.5 * a_max * t * t;
    return v0 * t1 + 0.5 * a_max * t1 * t1 + v_max * (t - t1);
  }
};

// A goal-like sample inside a gap of the target lane (see the header comment, step 5).
struct GapBias {
  double probability = 0.0;
  std::vector<LaneVehicle> vehicles;  // the target lane's, sorted by p (VehiclesInLane)
  std::vector<Gap> gaps;              // reachable gaps (indices into vehicles) ...
  std::vector<double> times;          // ... and their earliest alignment [s]
  double ego_length = 4.5;
  double margin_lon = 0.5;  // the model's margins and headway keep the ego off the boxes
  double margin_lon_growth = 0.3;
  double time_headway = 0.8;
  double lateral_tolerance = 0.5;  // the goal's tolerances
  double dtheta_tolerance = 0.026;
  double min_plan_duration = 3.0;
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

// The heading offset of the period after one held at `dtheta`, changed by `change` (clamped).
double NextDtheta(double dtheta, double change, const VehicleLimits& limits) {
  return std::clamp(dtheta + change, -limits.dtheta_max, limits.dtheta_max);
}

// A plan re-simulated from a start: `plan` keeps what was replayed -- the valid prefix, up to
// the first goal state if asked -- with the state after every period and the cost (by motion, as
// SST adds it up).
struct Replay {
  std::vector<PlanMotion> plan;
  std::vector<SpaceTimeState> states;  // start, then the end of every valid period
  double cost = 0.0;
  bool complete = false;  // no period was invalid
  bool goal = false;      // the last state lies in the goal region
  int periods() const { return static_cast<int>(states.size()) - 1; }
};

Replay ReplayPlan(const SpaceTimeMergeProblem& problem, const SpaceTimeState& start,
                  const std::vector<PlanMotion>& plan, double period, bool stop_at_goal) {
  Replay replay;
  replay.states.push_back(start);
  SpaceTimeState s = start;
  for (const PlanMotion& motion : plan) {
    const SpaceTimeState from = s;
    int done = 0;
    bool invalid = false;
    while (done < motion.periods && !replay.goal) {
      const EgoControl control{motion.a,
                               NextDtheta(s.dtheta, motion.dtheta_change, problem.limits())};
      const std::optional<SpaceTimeState> next = problem.Advance(s, control, period);
      if (!next) {
        invalid = true;
        break;
      }
      s = *next;
      ++done;
      replay.states.push_back(s);
      replay.goal = stop_at_goal && problem.InGoal(s);
    }
    if (done > 0) {
      replay.plan.push_back(PlanMotion{motion.a, motion.dtheta_change, done});
      replay.cost += problem.MotionCost(from, s);
    }
    if (invalid) return replay;
    if (replay.goal) break;
  }
  replay.complete = true;
  if (!stop_at_goal) replay.goal = replay.periods() > 0 && problem.InGoal(s);
  return replay;
}

// A rule rollout (one control per period, dtheta in the ego's lane at each state) as a plan:
// dtheta changed per period in the target lane's frame, the change capped at max_change (the
// search's control space); consecutive periods with the same control merged into one motion of
// at most max_periods, as SST holds a control.
std::vector<PlanMotion> SeedPlan(const RolloutResult& rollout, const SpaceTimeMergeProblem& problem,
                                 const SpaceTimeState& start, double max_change, int max_periods) {
  std::vector<PlanMotion> plan;
  double held = start.dtheta;
  for (std::size_t k = 0; k < rollout.controls.size(); ++k) {
    const EgoControl& u = rollout.controls[k];
    const double wanted = problem.ToTargetLaneDtheta(rollout.states[k], u.dtheta);
    const double change = std::clamp(wanted - held, -max_change, max_change);
    held = NextDtheta(held, change, problem.limits());
    if (!plan.empty() && plan.back().a == u.a && plan.back().dtheta_change == change &&
        plan.back().periods < max_periods) {
      ++plan.back().periods;
    } else {
      plan.push_back(PlanMotion{u.a, change, 1});
    }
  }
  return plan;
}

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

// Where the executed control came from (stat "plan_source").
enum PlanSource { kSourceSst = 0, kSourceWarmStart = 1, kSourceRuleSeed = 2, kSourceBraking = 3 };

// Lateral command keeping the ego's own lane (offset `error` from its centre) [rad].
double KeepLane(double error, double v, double period, double k_lateral, double dtheta_max) {
  const double v_eff = std::max(v, 1.0);
  const double magnitude = std::abs(error);
  if (magnitude == 0.0) return 0.0;
  double theta = std::asin(std::min(1.0, k_lateral * magnitude / v_eff));
  if (period > 0.0) theta = std::min(theta, std::asin(std::min(1.0, magnitude / (v_eff * period))));
  theta = std::min(theta, dtheta_max);
  return error > 0.0 ? -theta : theta;
}

}  // namespace

// ---- Params -------------------------------------------------------------------------------------

bool OmplSstParams::IsValid(std::string* error) const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  const SpaceTimeMergeParams& m = model;
  if (!positive(m.horizon)) return Fail(error, "horizon_s must be > 0");
  if (!positive(m.min_plan_duration) || m.min_plan_duration >= m.horizon) {
    return Fail(error, "min_plan_duration_s must be > 0 and < horizon_s");
  }
  if (!positive(m.check_step)) return Fail(error, "check_step_s must be > 0");
  if (!positive(m.integration_step) || m.integration_step > m.check_step) {
    return Fail(error, "integration_step_s must be > 0 and <= check_step_s");
  }
  if (!positive(m.v_des) || !positive(m.v_max))
    return Fail(error, "v_des_mps, v_max_mps must be > 0");
  if (!positive(m.goal_lateral_tolerance))
    return Fail(error, "goal_lateral_tolerance_m must be > 0");
  if (!(m.goal_dtheta_tolerance >= 0.01 * yaml::kRadiansPerDegree &&
        m.goal_dtheta_tolerance <= 45.0 * yaml::kRadiansPerDegree)) {
    return Fail(error, "goal_dtheta_tolerance_deg must be in [0.01, 45]");
  }
  if (!positive(m.headway_ramp)) return Fail(error, "headway_ramp_s must be > 0");
  if (!positive(m.max_dtheta_change)) return Fail(error, "max_dtheta_change_deg must be > 0");
  for (const double v : {m.terminal_check, m.margin_lon, m.margin_lon_growth, m.margin_lat,
                         m.time_headway, m.usable_width_margin, m.lateral_prediction, m.w_lateral,
                         m.w_speed, m.w_accel, m.w_jerk, m.w_dtheta, m.w_dtheta_rate}) {
    if (!non_negative(v)) return Fail(error, "margins, prediction times and weights must be >= 0");
  }
  if (max_iterations < 1) return Fail(error, "max_iterations must be >= 1");
  if (!(budget_fraction > 0.0 && budget_fraction <= 1.0)) {
    return Fail(error, "budget_fraction must be in (0, 1]");
  }
  if (!positive(max_motion_duration)) return Fail(error, "max_motion_duration_s must be > 0");
  if (!positive(selection_radius) || !positive(pruning_radius)) {
    return Fail(error, "selection_radius and pruning_radius must be > 0");
  }
  if (!(zero_control_probability >= 0.0 && zero_control_probability <= 1.0)) {
    return Fail(error, "zero_control_probability must be in [0, 1]");
  }
  if (!(headway_urgency_shrink >= 0.0 && headway_urgency_shrink <= 1.0)) {
    return Fail(error, "headway_urgency_shrink must be in [0, 1]");
  }
  if (!(gap_bias_probability >= 0.0 && gap_bias_probability <= 1.0)) {
    return Fail(error, "gap_bias_probability must be in [0, 1]");
  }
  if (seed_gaps < 0) return Fail(error, "seed_gaps must be >= 0");
  std::string why;
  if (!seed_policy.IsValid(&why)) return Fail(error, "seed_policy: " + why);
  if (!positive(fallback_decel)) return Fail(error, "fallback_decel_mps2 must be > 0");
  if (!positive(k_lateral)) return Fail(error, "k_lateral_per_s must be > 0");
  return true;
}

// ---- Planner ------------------------------------------------------------------------------------

struct OmplSstPlanner::Corridors {
  struct Entry {
    const Road* road;
    int target;
    int merge;
    Side side;
    std::unique_ptr<MergeCorridor> corridor;
  };
  std::vector<Entry> entries;
  const Entry* last = nullptr;  // the one used at the previous call
};

OmplSstPlanner::OmplSstPlanner(OmplSstParams params)
    : params_(std::move(params)), corridors_(std::make_unique<Corridors>()) {
  std::string error;
  if (!params_.IsValid(&error)) throw std::invalid_argument(error);
  // OMPL logs every solve at INFO level; keep warnings and errors only (process-wide setting).
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
}

OmplSstPlanner::~OmplSstPlanner() = default;

void OmplSstPlanner::DoReset(std::uint64_t seed, const ScenarioContext& context) {
  context_ = context;
  engine_.seed(seed);
  corridors_ = std::make_unique<Corridors>();
  previous_plan_.clear();
  previous_time_ = 0.0;
  calls_ = 0;
  failed_calls_ = 0;
}

const MergeCorridor& OmplSstPlanner::CorridorFor(const Observation& observation) {
  const Road& road = *observation.road;
  const int target = observation.target_lane;
  const EgoState& ego = observation.ego.state;
  int merge = -1;
  Side side = Side::kRight;  // side of the target lane on which the merge lane lies
  if (ego.lane != target) {
    merge = ego.lane;
    if (road.NeighborAt(ego.lane, Side::kLeft, ego.p) == target) {
      side = Side::kRight;
    } else if (road.NeighborAt(ego.lane, Side::kRight, ego.p) == target) {
      side = Side::kLeft;
    } else {
      side = road.MapToLane(ego.lane, ego.p, ego.d, target).d <= 0.0 ? Side::kRight : Side::kLeft;
    }
  } else if (corridors_->last != nullptr && corridors_->last->target == target &&
             corridors_->last->road == &road) {
    return *corridors_->last->corridor;  // merged: keep the corridor of the lane we came from
  } else if (const auto right = road.NeighborAt(target, Side::kRight, ego.p)) {
    merge = *right;
    side = Side::kRight;
  } else if (const auto left = road.NeighborAt(target, Side::kLeft, ego.p)) {
    merge = *left;
    side = Side::kLeft;
  }
  for (const Corridors::Entry& entry : corridors_->entries) {
    if (entry.road == &road && entry.target == target && entry.merge == merge &&
        entry.side == side) {
      corridors_->last = &entry;
      return *entry.corridor;
    }
  }
  const double width = observation.ego.width;
  corridors_->entries.push_back(
      Corridors::Entry{&road, target, merge, side,
                       std::make_unique<MergeCorridor>(road, target, merge, side, width,
                                                       params_.model.usable_width_margin)});
  corridors_->last = &corridors_->entries.back();
  return *corridors_->last->corridor;
}

PlanResult OmplSstPlanner::DoPlan(const Observation& observation, const PlanningBudget& budget) {
  const auto call_start = std::chrono::steady_clock::now();
  if (observation.road == nullptr) throw std::invalid_argument("observation without a road");
  const Road& road = *observation.road;
  const EgoObservation& ego = observation.ego;
  if (ego.state.lane < 0 || ego.state.lane >= road.num_lanes() || observation.target_lane < 0 ||
      observation.target_lane >= road.num_lanes()) {
    throw std::invalid_argument("ego lane or target lane is not a lane of the road");
  }
  const VehicleLimits& limits = observation.limits;
  const double period =
      observation.control_period > 0.0 ? observation.control_period : context_.control_period;

  // ---- The merge policy's view of the call: the reachable gaps (rule seeds, sampling bias).
  // Its heading rate is capped at what the search allows per period, so that its rollouts are
  // plans of SST's control space rather than plans the conversion has to slow down.
  MergePolicyParams policy = params_.seed_policy;
  policy.dtheta_rate_max =
      std::min(policy.dtheta_rate_max, params_.model.max_dtheta_change / period);
  const MergeScene scene(observation, observation.target_lane, policy.Scene());
  // Forced merging: the predicted vehicles' headway boxes shrink as the merge lane runs out
  // (urgency u from where the change becomes allowed to the deadline, at step k where the ego
  // would be at its current speed), as the rule planners' critical gaps do; with the full
  // 0.8 s no plan fits a dense platoon's 35 m gaps at 23 m/s.
  const bool forced = scene.needs_change() && std::isfinite(scene.deadline()) &&
                      std::isfinite(scene.change_from());
  const auto urgency_at = [&](double p) {
    return forced ? ForcedMergeUrgency(p, scene.change_from(), scene.deadline()) : 0.0;
  };
  const double urgency = urgency_at(ego.state.p);
  const SpaceTimeMergeParams& model = params_.model;

  // ---- Time grid: OMPL propagates one control period per step; validity is checked every
  // `check` seconds within it; a motion lasts 1..max_periods periods.
  const int checks_per_period =
      std::max(1, static_cast<int>(std::lround(period / model.check_step)));
  const double check = period / checks_per_period;
  const int max_periods =
      std::max(1, static_cast<int>(std::lround(params_.max_motion_duration / period)));
  const int prediction_steps =
      static_cast<int>(
          std::ceil((model.horizon + max_periods * period + model.terminal_check) / check)) +
      1;

  const MergeCorridor& corridor = CorridorFor(observation);
  const OrientedBox ego_now = BoxAt(VehiclePose{ego.position, ego.heading}, ego.length, ego.width);
  std::vector<double> headway_scale(prediction_steps + 1, 1.0);
  for (int k = 0; k <= prediction_steps; ++k) {
    headway_scale[k] =
        1.0 - params_.headway_urgency_shrink * urgency_at(ego.state.p + ego.state.v * k * check);
  }
  const PredictedTraffic traffic(road, observation.others, model, check, prediction_steps,
                                 &ego_now, headway_scale);
  const SpaceTimeMergeProblem problem(road, corridor, traffic, model, limits, ego.length,
                                      ego.width);
  const SpaceTimeState start = problem.StartState(observation);

  PlanResult result;
  auto& stats = result.stats;
  stats["start_invalid"] = traffic.Overlaps(problem.EgoBox(start), 0) ? 1.0 : 0.0;
  // Where the merge lane ends ahead (target frame) while the ego is on it; NaN otherwise.
  double ramp_end = std::numeric_limits<double>::quiet_NaN();
  if (ego.state.lane != observation.target_lane) {
    if (const std::optional<double> end = corridor.RampEnd(start.p)) ramp_end = *end;
  }
  if (std::isfinite(ramp_end)) stats["merge_lane_end_m"] = ramp_end - start.p;

  stats["urgency"] = urgency;
  const PolicyEgo policy_ego{ego.state, ego.a, ego.dtheta, ego.length, ego.width};
  const std::vector<ReachableGap> reachable = ReachableGaps(scene, policy, policy_ego, limits);
  stats["reachable_gaps"] = static_cast<double>(reachable.size());

  // ---- Warm start: the previous plan's remainder, extended by straight cruising periods if it
  // ends before the goal.
  std::optional<Replay> warm;
  if (params_.warm_start && !previous_plan_.empty()) {
    int elapsed = static_cast<int>(std::lround((observation.time - previous_time_) / period));
    std::vector<PlanMotion> plan;
    for (PlanMotion motion : previous_plan_) {
      const int dropped = std::clamp(elapsed, 0, motion.periods);
      elapsed -= dropped;
      motion.periods -= dropped;
      if (motion.periods > 0) plan.push_back(motion);
    }
    if (!plan.empty()) {
      Replay replay = ReplayPlan(problem, start, plan, period, /*stop_at_goal=*/false);
      while (replay.complete && !replay.goal) {
        const SpaceTimeState end = replay.states.back();
        if (end.t + period > model.horizon + 1e-9 ||
            std::abs(end.dtheta) > model.max_dtheta_change) {
          break;
        }
        const PlanMotion tail{0.0, -end.dtheta, 1};
        const std::optional<SpaceTimeState> next = problem.Advance(
            end, EgoControl{0.0, NextDtheta(end.dtheta, tail.dtheta_change, limits)}, period);
        if (!next) break;
        replay.plan.push_back(tail);
        replay.states.push_back(*next);
        replay.cost += problem.MotionCost(end, *next);
        replay.goal = problem.InGoal(*next);
      }
      warm = std::move(replay);
    }
  }

  // ---- Rule seeds: the policy's own choice, each of the earliest reachable gaps, keeping the
  // lane (the last one matters for step 7: it is usually the safest plan when no gap is open).
  std::vector<Replay> seeds;
  if (params_.rule_seeds) {
    std::vector<MergeProposal> proposals = {MergeProposal{}};
    if (scene.needs_change() && ego.state.lane == scene.source_lane()) {
      const std::size_t gaps =
          std::min(reachable.size(), static_cast<std::size_t>(params_.seed_gaps));
      for (std::size_t g = 0; g < gaps; ++g) {
        MergeProposal fixed;
        fixed.gap = reachable[g].gap;
        proposals.push_back(fixed);
      }
      MergeProposal stay;
      stay.merge = false;
      proposals.push_back(stay);
    }
    const RolloutParams rollout_params{model.horizon, period, period};
    std::vector<std::vector<PlanMotion>> plans;
    for (const MergeProposal& proposal : proposals) {
      const RolloutResult rollout = RolloutMerge(scene, policy, proposal, MergePolicyState{},
                                                 policy_ego, limits, rollout_params);
      std::vector<PlanMotion> plan =
          SeedPlan(rollout, problem, start, model.max_dtheta_change, max_periods);
      // Proposals often coincide (no gap open: the policy's own choice is to keep the lane).
      if (std::find(plans.begin(), plans.end(), plan) != plans.end()) continue;
      seeds.push_back(ReplayPlan(problem, start, plan, period, /*stop_at_goal=*/true));
      plans.push_back(std::move(plan));
    }
  }
  int seeds_valid = 0;
  for (const Replay& seed : seeds) seeds_valid += seed.goal ? 1 : 0;
  stats["rule_seeds"] = static_cast<double>(seeds.size());
  stats["rule_seeds_valid"] = static_cast<double>(seeds_valid);

  // ---- Sampling bias towards the reachable gaps; their vehicles are in the next lane's frame,
  // the search's only if that lane is the target lane.
  GapBias bias;
  if (scene.next_lane() == observation.target_lane && scene.needs_change()) {
    bias.probability = params_.gap_bias_probability;
    bias.vehicles = scene.next_vehicles();
    for (const ReachableGap& gap : reachable) {
      bias.gaps.push_back(*gap.gap);
      bias.times.push_back(gap.time);
    }
    bias.ego_length = ego.length;
    bias.margin_lon = model.margin_lon;
    bias.margin_lon_growth = model.margin_lon_growth;
    bias.time_headway = model.time_headway;
    bias.lateral_tolerance = model.goal_lateral_tolerance;
    bias.dtheta_tolerance = model.goal_dtheta_tolerance;
    bias.min_plan_duration = model.min_plan_duration;
  }

  // ---- Search bounds.
  Reach reach;
  reach.start = start;
  reach.a_min = limits.a_min;
  reach.a_max = limits.a_max;
  reach.v_max = std::max(model.v_max, start.v);
  reach.dtheta_max = limits.dtheta_max;
  reach.horizon = model.horizon;
  const double t_end = model.horizon + max_periods * period;
  {
    const double p_hi = start.p + reach.PHigh(t_end);
    const double edge = corridor.OuterEdge(start.p - ego.length, p_hi + ego.length);
    const double far = (corridor.ramp_side() == Side::kLeft ? -0.5 : 0.5) *
                       road.lane(observation.target_lane).WidthFast(start.p);
    reach.d_low = std::min(std::min(edge, far) + 0.5 * ego.width, start.d);
    reach.d_high = std::max(std::max(edge, far) - 0.5 * ego.width, start.d);
  }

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
  long samples = 0;
  long propagations = 0;
  space->setStateSamplerAllocator([this, &reach, &bias, &samples](const ob::StateSpace* s) {
    return std::make_shared<ReachableSetSampler>(s, &engine_, reach, &bias, &samples);
  });

  auto controls = std::make_shared<oc::RealVectorControlSpace>(space, 2);
  ob::RealVectorBounds control_bounds(2);
  control_bounds.setLow(0, limits.a_min);
  control_bounds.setHigh(0, limits.a_max);
  control_bounds.setLow(1, -model.max_dtheta_change);
  control_bounds.setHigh(1, model.max_dtheta_change);
  controls->setBounds(control_bounds);
  controls->setControlSamplerAllocator([this, &limits](const oc::ControlSpace* c) {
    return std::make_shared<MixedControlSampler>(
        c, &engine_, limits, params_.model.max_dtheta_change, params_.zero_control_probability);
  });

  auto si = std::make_shared<oc::SpaceInformation>(space, controls);
  si->setStatePropagator([&problem, &propagations, &limits](const ob::State* from,
                                                            const oc::Control* control,
                                                            double duration, ob::State* to) {
    ++propagations;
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
  si->setStateValidityChecker([raw_space, &problem](const ob::State* state) {
    return raw_space->satisfiesBounds(state) && problem.IsValid(FromOmpl(state));
  });
  si->setPropagationStepSize(period);
  si->setMinMaxControlDuration(1, max_periods);
  si->setup();

  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  {
    ob::ScopedState<> start_state(space);
    ToOmpl(start, start_state.get());
    pdef->addStartState(start_state);
  }
  pdef->setGoal(std::make_shared<MergeGoal>(si, &problem));
  pdef->setOptimizationObjective(std::make_shared<MergeObjective>(si, &problem));

  const std::uint_fast32_t sst_seed = static_cast<std::uint_fast32_t>(engine_() & 0xffffffffu);
  SeededSst sst(si, sst_seed);
  sst.setProblemDefinition(pdef);
  sst.setSelectionRadius(params_.selection_radius);
  sst.setPruningRadius(params_.pruning_radius);
  sst.setup();
  // The search gets what is left of budget_fraction after everything above (seeds included).
  const double spent =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - call_start).count();
  const double seconds = std::max(0.0, params_.budget_fraction * budget.time_ms * 1e-3 - spent);
  const long max_iterations = params_.max_iterations;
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
  stats["nodes_sampled"] = static_cast<double>(samples);
  stats["propagations"] = static_cast<double>(propagations);
  stats["time_limited"] = samples < max_iterations ? 1.0 : 0.0;

  // ---- SST's plan (exact), or its node nearest to the goal (approximate; for step 7 only).
  std::optional<std::vector<PlanMotion>> sst_plan;
  double sst_cost = std::numeric_limits<double>::infinity();
  std::optional<Replay> sst_approximate;
  if (status == ob::PlannerStatus::EXACT_SOLUTION && pdef->hasExactSolution()) {
    std::vector<PlanMotion> plan =
        PathPlan(*pdef->getSolutionPath()->as<oc::PathControl>(), period);
    if (!plan.empty()) {
      sst_plan = std::move(plan);
      sst_cost = sst.best_cost();
      stats["sst_cost"] = sst_cost;
    }
  } else if (status == ob::PlannerStatus::APPROXIMATE_SOLUTION && pdef->getSolutionPath()) {
    const std::vector<PlanMotion> plan =
        PathPlan(*pdef->getSolutionPath()->as<oc::PathControl>(), period);
    if (!plan.empty()) {
      sst_approximate = ReplayPlan(problem, start, plan, period, /*stop_at_goal=*/false);
    }
  }
  stats["solution_found"] = sst_plan ? 1.0 : 0.0;

  // ---- The cheapest goal-reaching plan (ties: SST, then the warm start, then the seeds).
  const std::vector<PlanMotion>* chosen = nullptr;
  double chosen_cost = 0.0;
  int source = kSourceBraking;
  const auto consider = [&](const std::vector<PlanMotion>& plan, double cost, int from) {
    if (plan.empty() || (chosen != nullptr && !(cost < chosen_cost))) return;
    chosen = &plan;
    chosen_cost = cost;
    source = from;
  };
  if (sst_plan) consider(*sst_plan, sst_cost, kSourceSst);
  if (warm && warm->complete && warm->goal) consider(warm->plan, warm->cost, kSourceWarmStart);
  for (const Replay& seed : seeds) {
    if (seed.goal) consider(seed.plan, seed.cost, kSourceRuleSeed);
  }
  const bool plan_found = chosen != nullptr;

  // ---- None: the plan that keeps the ego on the road and clear of the traffic longest -- its
  // valid periods (cut at the first invalid one) plus how long the fallback's gentle braking
  // (fallback_decel_mps2) after them stays clear (ClearTime over terminal_check_s), so that a
  // plan ending where only an emergency stop, or none, avoids a collision or the lane's end does
  // not count as safe -- then the cheapest. A plan that ends
  // valid is a safe start even if it misses the goal: the next call replans from where it leads
  // (and re-checks it as the warm start).
  if (!plan_found) {
    const Replay* safest = nullptr;
    double safest_time = 0.0;
    const auto consider_safe = [&](const Replay& replay, int from) {
      if (replay.periods() < 1) return;
      const double time =
          replay.periods() * period +
          problem.ClearTime(replay.states.back(), -params_.fallback_decel, model.terminal_check);
      if (safest != nullptr && (time < safest_time - 1e-9 ||
                                (time < safest_time + 1e-9 && !(replay.cost < safest->cost)))) {
        return;
      }
      safest = &replay;
      safest_time = time;
      source = from;
    };
    if (sst_approximate) consider_safe(*sst_approximate, kSourceSst);
    if (warm) consider_safe(*warm, kSourceWarmStart);
    for (const Replay& seed : seeds) consider_safe(seed, kSourceRuleSeed);
    if (safest != nullptr) {
      chosen = &safest->plan;
      stats["fallback_safe_s"] = safest_time;
    }
  }

  ++calls_;
  if (!plan_found) ++failed_calls_;
  stats["plan_found"] = plan_found ? 1.0 : 0.0;
  stats["fallback"] = plan_found ? 0.0 : 1.0;
  stats["failure_rate"] = static_cast<double>(failed_calls_) / static_cast<double>(calls_);
  stats["plan_source"] = static_cast<double>(source);
  stats["warm_start_used"] = source == kSourceWarmStart ? 1.0 : 0.0;

  if (chosen != nullptr) {
    if (plan_found) stats["solution_cost"] = chosen_cost;
    int periods = 0;
    for (const PlanMotion& motion : *chosen) periods += motion.periods;
    stats["plan_duration_s"] = periods * period;
    stats["plan_segments"] = static_cast<double>(chosen->size());
    const PlanMotion& first = chosen->front();
    result.control.a = std::clamp(first.a, limits.a_min, limits.a_max);
    result.control.dtheta =
        std::clamp(problem.ToEgoLaneDtheta(observation, start,
                                           NextDtheta(start.dtheta, first.dtheta_change, limits)),
                   -limits.dtheta_max, limits.dtheta_max);
    // Predicted trajectory at the check step.
    const auto add_point = [&](const SpaceTimeState& state) {
      const VehiclePose pose = problem.Pose(state);
      result.predicted_trajectory.push_back(
          PlannedPoint{state.t, pose.position.x(), pose.position.y(), state.v});
    };
    SpaceTimeState s = start;
    add_point(s);
    for (const PlanMotion& motion : *chosen) {
      for (int j = 0; j < motion.periods; ++j) {
        const EgoControl control{motion.a, NextDtheta(s.dtheta, motion.dtheta_change, limits)};
        for (int k = 0; k < checks_per_period; ++k) {
          s = problem.Propagate(s, control, check);
          add_point(s);
        }
      }
    }
    previous_plan_ = *chosen;
    previous_time_ = observation.time;
    return result;
  }

  // ---- Nothing valid for even a period: brake within the limits, keep the lane.
  double decel = params_.fallback_decel;
  if (std::isfinite(ramp_end)) {
    const double room = ramp_end - start.p - 0.5 * ego.length - 1.0;
    decel = room > 0.0 ? std::max(decel, ego.state.v * ego.state.v / (2.0 * room)) : -limits.a_min;
  }
  result.control.a = ego.state.v > 0.0 ? std::max(limits.a_min, -decel) : 0.0;
  result.control.dtheta =
      KeepLane(ego.state.d, ego.state.v, period, params_.k_lateral, limits.dtheta_max);
  previous_plan_.clear();
  return result;
}

std::unique_ptr<Planner> MakeOmplSstPlanner(const yaml::RawNode& params) {
  return std::make_unique<OmplSstPlanner>(ReadPlannerParams<OmplSstParams>(params));
}

}  // namespace merge
