#pragma once
// The POMDP of the on-ramp merging paper as a generative model for the ABT solver
// (planners/pomdp_abt/solver/model.h).
//
// External documentation: A. Kollarcik, Z. Hanzalek, "POMDP-Based Trajectory Planning for On-Ramp
// Highway Merging" (../shared/reference/pomdp-onramp-merging-paper.tex), section Methodology;
// every equation below is named as it appears there.
//
// State (Topology Discretization): the ego s_0 = [p_0, d_0, v_0, mu_0] and every other vehicle
// s_i = [p_i, v_i, mu_i] on the discretised lanes of models/road.h (p along the lane's
// centreline [m], d signed offset, left positive [m], v [m/s], mu the lane index). The state also
// carries, outside the paper's vector, the heading offset Delta theta held on arrival (used by
// the heuristic's crash test), the planning-step index `time`, and the order of the vehicles by
// (lane, p) from the previous step (so leaders are found by an insertion sort that is O(n) on an
// already sorted order). At most kMaxVehicles other vehicles: the nearest to the ego are modelled.
//
// Actions: A = accelerations x heading offsets (Table 1: {-1, -0.5, 0, 0.5, 1} m/s^2 x
// {-2, -1, -0.5, 0, 0.5, 1, 2} deg), index = i_a * |dthetas| + i_dtheta; each is clamped to the
// vehicle limits so the model steps what the vehicle executes. With actions.keep_target_lane
// (default; not in the paper, see pomdp_abt_params.h) IsActionAllowed admits, once the ego is in
// the target lane, only actions whose ego step keeps its centre inside that lane. With
// actions.dtheta_reference_speed_mps > 0 (issue 22, not in the paper) the set's heading offsets
// are scaled by v_ref / v when the root's ego speed v is below v_ref, up to the vehicle's limit
// (SetRoot): the whole search of a planning call, the heuristic's Delta theta_max and the
// executed control use the scaled set. Scaled per call and not per state: per state, braking
// would have made the offsets grow within an episode, and a stop before a jammed lane's end
// looked worse than driving on into the queue.
//
// Transition (Dynamics Model), one step of dt = the planning period (Table 1: 1 s):
//  - ego: the Frenet point model with lane change, eqs. p_hat, d_hat, modelEgoFirst..Last, exactly
//    as models/vehicle_models.h's StepEgoFast (lane switch at the half width, v clamped at 0),
//    with the re-projection epsilon/d_nu(lambda_mu(p_hat, d_hat)) on lookup tables (lane_tables.h);
//  - others: the single-mass model, eqs. modelNonEgoFirst..Last (models/vehicle_models.h's
//    StepNonEgo, [nu1, nu2] ~ N(0, Q)), with the IDM acceleration of eq. IDM, [omega1, omega2] ~
//    N(0, Sigma) drawn per vehicle and step. The desired velocity is Table 1's v_des, or with
//    idm.v_des_from_speed (default; not in the paper, see pomdp_abt_params.h) the vehicle's
//    measured speed at the current planning call. The leader of a vehicle is the nearest vehicle
//    ahead of it in its own lane (by p); the ego is its leader when the ego is in that lane (mu_0 =
//    mu_i) ahead of it and nearer than that vehicle. Gaps are bumper to bumper (centre distance
//    minus half lengths).
//
//    With yielding.enabled (issue 22, not in the paper; pomdp_abt_params.h) a vehicle of the
//    target lane behind the ego, while the ego is in a lane next to it that ends, also follows the
//    ego when it yields to it (models/yielding.h's test, the ego's held and chosen heading
//    offsets as its signal), braking at most at the vehicle's yield deceleration, which each
//    particle draws per vehicle (0: the driver does not yield).
//
// Observation (Observation Model, eq. measurement_model): z_i = [phi_mu(p_i), v_i psi_mu(p_i),
// psi_mu(p_i)] + zeta, zeta ~ N(0, R), of every other vehicle, generated from the next state.
// The heading part is a deterministic function of (mu_i, p_i) with Table 1's R (heading variance
// 0) and is not stored: the mapping below does not use it. The ego is not part of the observation:
// it is known exactly (paper assumption (ii)) -- see "Belief and ego" below.
//
// Observation mapping (TAPIR's approach for continuous observations: an observation joins the
// nearest existing observation edge of its action node within a threshold, else opens a new
// edge). The distance between two observations of the same time step, in metres:
//     D(z, z') = max_i ( |pos_i - pos'_i| + t_v |vel_i - vel'_i| ),
// the largest over vehicles of the position difference plus the position difference the
// velocity difference makes over t_v (observation.velocity_weight_s, default 1 s = one planning
// period). Why this form: a max over vehicles makes "same" mean "every vehicle is where the
// other observation has it", so one vehicle in a different gap is a different observation
// (a sum or mean would hide it among many small differences); metres are the unit in which a
// merge decision is sensitive (gaps, box overlap), and a velocity difference matters as the gap
// it opens within one step. D is used with two thresholds, for two different jobs:
//  - The belief update (observation.update_threshold_m, default 2 m): between BeginUpdate and
//    EndUpdate the solver propagates the previous root's particles with the executed action and
//    keeps those whose observation is within 2 m of the real one (rejection sampling; the
//    distance returned is 0 for a kept particle and +inf otherwise). The IDM noise Sigma spreads
//    a one-step prediction by a few decimetres while adjacent lane centres are 3.75 m apart: 2 m
//    keeps the lane hypotheses apart and accepts the ordinary spread. With the default search
//    threshold below the real observation is never mapped onto an existing edge of the search
//    tree (distance +inf): such an edge holds every outcome of the action, not filtered by the
//    measurement, so the new root is always made by this update (observation_in_tree = 0). With
//    a finite search threshold it maps onto the nearest edge within it and that subtree is
//    reused, as in TAPIR.
//  - The search (observation.threshold_m = the solver's threshold, default .inf: one edge per
//    action node, D is not evaluated). Branching on observations inside the search has no
//    statistical value at Table 1's budget -- 10,000 episodes over 35 actions leave ~285 episodes
//    per root action and a few per action node two levels down -- but it decides where episodes
//    end: an episode stops after the first untried action, i.e. at the first new belief node, and
//    the paper's heuristic (a few hundred) is about two orders of magnitude smaller than one
//    step's reward before the merge (R_cst + R_end (...) + R_dist d_des^2, about 1.5e4). An
//    episode cut short by a new observation edge therefore looks better than a longer one, and
//    the Monte Carlo mean of a root action drifts with how much its subtree happened to branch.
//    With 2 m at every depth the choice between accelerations was decided by that noise (in
//    scenario 1 the mean acceleration of a run fell anywhere in [-0.8, 0.7] m/s^2 over 30 runs,
//    and different seeds chose different accelerations on the same initial belief); with one
//    edge per action every root action gets episodes of the same lengths (breadth-first growth
//    under Table 1's large c), and the choice is the same on every seed. The tree still plans on
//    the belief: every node holds the particles of the episodes through it. (A search
//    observation is then never read, so Step generates the measurement z only during the belief
//    update or with a finite threshold.)
// No ObservationKey: the default search compares nothing, and the update compares each candidate
// with the one real observation.
//
// Reward (Reward Function and Heuristics), R(s, a) on the state s^k and action a^k as the
// paper's r^k = r_vel(s_0^k) + r_input(a_0^k, Dtheta^k) + r_crash(s^k) + r_change(s^k)
// - R_center (d_0^k)^2:
//  - r_vel: Dv = v_des - v_0, -R_vel Dv if Dv >= 1, else -R_vel Dv^2;
//  - r_input: -R_acc a^2 - R_steer Dtheta^2;
//  - r_crash: -R_crash if the ego's rectangle (pose lambda_mu0(p_0, d_0), heading psi + Dtheta^k)
//    overlaps another vehicle's (pose phi_mui(p_i), heading psi_mui(p_i)) -- models/collision.h
//    BoxesOverlap -- or the bounds are exceeded: models/collision.h CheckLaneBounds (the paper's
//    bound test on a side with no neighbour lane), or the ego is at or past the end of a lane that
//    ends and is not the target lane (not in the paper: the simulator ends such a run off road).
//    Two additions, not in the paper (pomdp_abt_params.h gives the reasons; crash_substeps: 1 and
//    collision_margin_m: 0 are the paper's test): the overlap is tested at reward.crash_substeps
//    instants of the step from s^k (the ego and the others moving linearly in lane coordinates
//    between s^k and s^k+1; the simulator tests every frame, and a vehicle passing at a few m/s
//    can overlap the laterally moving ego between two 1 s instants), and the ego's rectangle is
//    enlarged by reward.collision_margin_m on every side;
//  - r_change, when mu_0 != mu_des: -R_cst - R_end (1 / t_left + p_0 / l_mu0) - R_dist d_des^2,
//    with t_left = (l_mu0 - p_0) / v_0 floored at reward.min_time_left_s (not in the paper: keeps
//    the term finite at the lane's end) and d_des = d_mu_des(lambda_mu0(p_0, d_0));
//  - -R_center d_0^2.
// The state's own crash term is in the reward of the step that leaves it; the last state of an
// episode is valued by the heuristic, which is why the paper's h contains r_crash:
//     h(s) = -R_h |d_des / (v_0 sin(Dtheta_max))| + r_crash(s),
// Dtheta_max the largest |Dtheta| of the action set, v_0 floored at 0.1 m/s, r_crash with the
// state's held Dtheta. No state is terminal. Not in the paper (issue 22, reward.lane_end_stop):
// h also counts -R_crash when the ego, in a lane that ends, cannot stop before the lane's stop
// point (simulation/lane_end_guard.h) braking at the action set's strongest deceleration, in the
// model's own 1 s steps (ModelStopDistance); the action set has braking actions more
// (actions.brake_mps2, -4 m/s^2 with each heading offset of the set, or straight ahead only
// without actions.brake_steers), legal only where stopping there needs more than
// actions.brake_from_mps2 (2 m/s^2); and with actions.keep_stoppable an action after which the
// ego could no longer stop before that point is not legal (unless it could not already).
//
// Lane probabilities (Observation Model): for a measured vehicle at position p with heading theta,
// for each lane mu with e = epsilon_mu(p): D = |p - phi_mu(e)|, f1 = exp(-(D / w)^4),
// f2 = exp(3 (alpha - 1)), alpha = theta . psi_mu(e), P(i, mu) = f1 f2 / sum_j f1 f2. Here w is
// the lane's half width w(e) / 2: the paper's w is the distance from the centreline to the lane's
// edge (its lane change and bound tests compare the centre offset d with w; models/
// vehicle_models.h and models/collision.h read it the same way). With the full width a vehicle
// on its lane's centre would get f1 = e^-1 for each adjacent lane (P ~ 0.6 for its own lane),
// with the half width P ~ 1 and a vehicle on the boundary line is 50/50.
//
// Particles from a measurement (initial belief, replenishment, rebuild): per vehicle the lane is
// drawn from P(i, .), p = epsilon_mu(measured position) + N(0, R_pos) (the along-lane share of
// the position noise), v = measured velocity . psi_mu(p) + N(0, R_vel), clamped at 0; the ego is
// exact.
//
// Belief and ego: the ego is known exactly, but the model's one-step ego prediction differs from
// the executed motion (the simulator integrates the same Frenet model at its frame rate: about
// a dt^2 / 2 in p). Particles propagated by the belief update carry the predicted ego; so the
// model holds the measured ego of the current root (SetRoot) and Step uses it in place of the
// ego of every root particle (state.time == root time): episodes always start from the true ego.
//
// Hot path: no heap allocation, no spline evaluation or projection search (lane geometry through
// Lane::*Fast tables and LaneTables), trigonometry only for the per-action cos/sin (precomputed)
// and for boxes that pass the bounding-circle test.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "models/idm.h"
#include "models/road.h"
#include "models/vehicle_models.h"
#include "planners/pomdp_abt/lane_tables.h"
#include "planners/pomdp_abt/pomdp_abt_params.h"
#include "planners/pomdp_abt/solver/model.h"
#include "planners/pomdp_abt/solver/random.h"
#include "simulation/observation.h"

namespace merge {

/// models/idm.h's IdmAcceleration, precomputed for the hot loop: the same formula and guards,
/// with (v / v0)^delta by repeated multiplication when delta is a whole number from 1 to 8
/// (Table 1: 4) instead of std::pow (which was the largest single cost of a model step).
class FastIdm {
 public:
  explicit FastIdm(const IdmParams& params = {});
  /// Equal to IdmAcceleration(v, v_lead, gap, params, omega1, omega2) up to rounding.
  double Acceleration(double v, double v_lead, double gap, double omega1, double omega2) const {
    return Acceleration(v, v_lead, gap, params_.v_des, omega1, omega2);
  }
  /// The same with the desired velocity v_des [m/s] in place of params.v_des.
  double Acceleration(double v, double v_lead, double gap, double v_des, double omega1,
                      double omega2) const {
    const double v0 = std::max(v_des + omega1, kIdmMinDesiredVelocity);
    const double base = std::max(v, 0.0) / v0;
    double free_term;
    if (integer_delta_ > 0) {
      free_term = base;
      for (int k = 1; k < integer_delta_; ++k) free_term *= base;
    } else {
      free_term = std::pow(base, params_.delta);
    }
    double interaction = 0.0;
    if (gap != kIdmFreeRoadGap) {
      double dynamic = v * params_.tau + v * (v - v_lead) * inverse_two_sqrt_ab_;
      if (params_.clip_desired_gap) dynamic = std::max(0.0, dynamic);
      const double ratio = (params_.d_min + dynamic) / std::max(gap, kIdmMinGap);
      interaction = ratio * ratio;
    }
    return params_.a_max * (1.0 - free_term - interaction) + omega2;
  }

 private:
  IdmParams params_;
  int integer_delta_ = 0;  // 0: use std::pow
  double inverse_two_sqrt_ab_ = 0.0;
};

/// Capacity of a state: the number of other vehicles the model can hold.
inline constexpr int kMaxVehicles = 24;
/// The unit of a state's yield decelerations [m/s^2] (at most 255 units).
inline constexpr double kYieldDecelUnit = 0.05;
/// Lane hypotheses kept per measured vehicle.
inline constexpr int kMaxLaneHypotheses = 4;

/// The lane hypotheses of one measured vehicle: P(i, mu) and its lane coordinates on each.
struct LaneHypothesis {
  int lane = -1;
  double probability = 0.0;  ///< P(i, mu), renormalised over the kept hypotheses
  double p = 0.0;            ///< epsilon_mu(measured position) [m]
  double v = 0.0;            ///< measured velocity . psi_mu(p), >= 0 [m/s]
};

/// One measured vehicle as the model uses it.
struct MeasuredVehicle {
  int track_id = -1;
  double length = 0.0;           ///< [m]
  double width = 0.0;            ///< [m]
  Vec2 position = Vec2::Zero();  ///< measured centre [m]
  Vec2 velocity = Vec2::Zero();  ///< measured velocity [m/s]
  int num_hypotheses = 0;
  std::array<LaneHypothesis, kMaxLaneHypotheses> hypotheses;
};

/// A planner Observation reduced to what the model needs: the exact ego and the selected
/// vehicles (the nearest belief.max_vehicles, in ascending track id order) with their lanes.
struct MergeMeasurement {
  double time = 0.0;  ///< [s]
  EgoState ego;
  double ego_dtheta = 0.0;  ///< heading offset being held [rad]
  int num_vehicles = 0;
  std::array<MeasuredVehicle, kMaxVehicles> vehicles;
};

class MergingModel {
 public:
  struct State {
    double p0 = 0.0;      ///< ego position along lane0 [m]
    double d0 = 0.0;      ///< ego signed offset [m]
    double v0 = 0.0;      ///< ego speed [m/s]
    double dtheta = 0.0;  ///< heading offset held on arrival [rad]
    std::int32_t lane0 = 0;
    std::int32_t time = 0;                ///< planning-step index: the root's time plus the depth
    std::array<float, kMaxVehicles> p{};  ///< other vehicles' positions [m]
    std::array<float, kMaxVehicles> v{};  ///< speeds [m/s]
    std::array<std::int8_t, kMaxVehicles> lane{};
    std::array<std::uint8_t, kMaxVehicles> order{};  ///< indices sorted by (lane, p)
    /// Each vehicle's yield deceleration in units of kYieldDecelUnit, 0: it does not yield
    /// (yielding.enabled only; one byte each, as particles are copied by value).
    std::array<std::uint8_t, kMaxVehicles> yield_decel{};
  };
  /// The measured positions and velocities of the model's vehicles (index as in the state).
  /// Where an observation comes from (see "Observation mapping").
  enum class ObservationKind : std::uint8_t {
    kSearch,    ///< generated by Step during the search
    kUpdate,    ///< generated by Step during the belief update (BeginUpdate .. EndUpdate)
    kMeasured,  ///< the real observation (MakeObservation)
  };
  struct Observation {
    ObservationKind kind = ObservationKind::kSearch;
    std::array<float, kMaxVehicles> x{}, y{};    ///< [m]
    std::array<float, kMaxVehicles> vx{}, vy{};  ///< [m/s]
  };
  struct Action {
    double a = 0.0;       ///< [m/s^2]
    double dtheta = 0.0;  ///< [rad]
    double cos_dtheta = 1.0;
    double sin_dtheta = 0.0;
  };

  /// `road` must outlive the model. dt is the planning period [s]. Throws std::invalid_argument
  /// for invalid params, a target lane not on the road or dt <= 0.
  MergingModel(const Road& road, int target_lane, double dt, double ego_length, double ego_width,
               const VehicleLimits& limits, const PomdpAbtParams& params);

  // ---- Measurement processing and belief set-up (planner side) ------------------------------

  /// Lane probabilities and lane coordinates of the measured vehicles (exact projections; once
  /// per planning call). Throws std::invalid_argument if the ego's lane is not on the road.
  MergeMeasurement Measure(const merge::Observation& observation) const;
  /// P(i, mu) for one measured vehicle (paper's f1, f2), the lanes above min_probability sorted
  /// by decreasing probability (at most kMaxLaneHypotheses), renormalised.
  void LaneProbabilities(const Vec2& position, const Vec2& velocity, const Vec2& heading,
                         MeasuredVehicle* vehicle) const;

  /// Makes the measurement's vehicles the model's vehicle set (sizes, ids, observation key).
  void SetVehicles(const MergeMeasurement& measurement);
  /// True if the measurement has exactly the model's vehicles (same track ids).
  bool SameVehicles(const MergeMeasurement& measurement) const;
  /// The measurement new particles are sampled from (SampleInitialState, MakeParticles), with
  /// their time index.
  void SetMeasurement(const MergeMeasurement& measurement, int time);
  /// The exact ego of the current root (see "Belief and ego") and the root's time index; with
  /// actions.dtheta_reference_speed_mps, scales the action set for the ego's speed.
  void SetRoot(const EgoState& ego, double dtheta, int time);
  int root_time() const { return root_time_; }
  /// Brackets Solver::Update: observations generated in between are compared with the real one
  /// at update_threshold_m (see "Observation mapping").
  void BeginUpdate() { updating_ = true; }
  void EndUpdate() { updating_ = false; }
  /// The real observation for Solver::Update: the measured vehicles in model order.
  Observation MakeObservation(const MergeMeasurement& measurement) const;

  // ---- The ABT model (solver/model.h) --------------------------------------------------------

  int NumActions() const { return static_cast<int>(actions_.size()); }
  void SampleInitialState(abt::Rng& rng, State& state);
  abt::StepResult Step(const State& state, int action, abt::Rng& rng, State& next,
                       Observation& observation);
  double Heuristic(const State& state);
  /// See "Observation mapping" above [m].
  double ObservationDistance(const Observation& a, const Observation& b) const;
  double ObservationDistance(const Observation& a, const Observation& b, double bound) const;
  /// D(a, b) = max_i (|pos_i - pos'_i| + t_v |vel_i - vel'_i|) [m].
  double MeasurementDistance(const Observation& a, const Observation& b) const {
    return MeasuredDistance(a, b, std::numeric_limits<double>::infinity());
  }
  /// OPTIONAL member of the solver's model: with observation.keep_target_lane, an action is
  /// allowed in the target lane only if the ego's (deterministic) step keeps its centre in it.
  bool IsActionAllowed(const State& state, int action);
  void MakeParticles(int action, const Observation& observation,
                     const abt::ParticleView<State>& previous, int count, abt::Rng& rng,
                     abt::ParticleWriter<State>& out);

  // ---- The model's pieces (also used by tests) -------------------------------------------------

  const Action& action(int index) const { return actions_[static_cast<std::size_t>(index)]; }
  int num_vehicles() const { return num_vehicles_; }
  const LaneTables& tables() const { return tables_; }
  double dt() const { return dt_; }

  /// R(s, a) of the paper on `state` as given (no root override), for the transition to `next`
  /// (whose vehicles' positions the crash test within the step interpolates).
  double Reward(const State& state, int action, const State& next) const;
  /// h(s) on `state` as given (no root override).
  double HeuristicOf(const State& state) const;
  /// r_crash(s) != 0 at the instant of `state`: collision or bounds exceeded with heading offset
  /// dtheta.
  bool Crashed(const State& state, double dtheta) const;
  /// r_crash of the step from `state` with `action` to `next`: bounds at `state`, collision at
  /// reward.crash_substeps instants t_k + j dt / crash_substeps, j = 0 .. crash_substeps - 1.
  bool CrashedDuring(const State& state, int action, const State& next) const;
  /// d_des = d_mu_des(lambda_mu0(p_0, d_0)) [m].
  double DesiredLaneOffset(const State& state) const;
  /// The ego part of one transition (eqs. p_hat .. modelEgoLast); p, d, v, lane of `next`.
  void StepEgo(const State& state, const Action& action, State* next) const;
  /// The ego's one-step prediction from `ego` with `action` (the same model as Step).
  EgoState PredictEgo(const EgoState& ego, int action) const;

 private:
  // The ego part of a state.
  struct Ego {
    double p = 0.0, d = 0.0, v = 0.0, dtheta = 0.0;
    int lane = 0;
  };
  static Ego EgoOf(const State& state) {
    return Ego{state.p0, state.d0, state.v0, state.dtheta, state.lane0};
  }
  // The ego a step starts from: the root's exact ego for a root particle.
  Ego StartEgo(const State& state) const {
    return state.time == root_time_ ? root_ego_ : EgoOf(state);
  }
  // The ego's motion within a step, in the frame of the lane it starts in: from (p, d) to
  // (p_hat, d_hat) at constant rate (the Frenet model holds v and Delta theta over the step).
  struct EgoMotion {
    double p_hat = 0.0, d_hat = 0.0;
  };
  /// The action set's heading offsets for the root's ego speed v (actions.
  /// dtheta_reference_speed_mps), and the heuristic's sin(Delta theta_max) with them.
  void ScaleActions(double v);
  double RewardOf(const Ego& ego, const Action& action, bool crashed) const;
  bool OutOfBounds(const Ego& ego, double dtheta) const;
  /// In a lane that ends (not the target lane), the ego cannot stop before its stop point
  /// braking at `braking` [m/s^2] (reward.lane_end_stop, the brake action's legality).
  bool CannotStop(const Ego& ego, double braking) const;
  /// How far the model's ego steps travel from speed v braking at `braking` [m/s^2 > 0] until
  /// they stop [m].
  double ModelStopDistance(double v, double braking) const;
  /// The closing speed on the nearest vehicle ahead in the ego's lane cannot be shed within the
  /// gap braking at `braking` [m/s^2] (actions.brake_for_leader, the brake action's legality).
  bool LeaderNeedsBraking(const Ego& ego, const State& state, double braking) const;
  /// Whether after `action` the ego can still stop before its lane's stop point at the set's
  /// strongest braking, or could not already; always without actions.keep_stoppable.
  bool KeepsStoppable(const Ego& ego, const Action& action) const;
  bool CollidesAt(const Ego& ego, double dtheta, const State& state) const;
  bool CollidesDuring(const Ego& ego, const EgoMotion& motion, double dtheta, const State& state,
                      const State& next, const Vec2* next_positions) const;
  bool CrashedOf(const Ego& ego, const State& state, double dtheta) const;
  double DesiredLaneOffsetOf(const Ego& ego) const;
  double HeuristicOf(const Ego& ego, const State& state) const;
  bool StaysInTargetLane(const Ego& ego, const Action& action) const;
  void StepEgoOf(const Ego& ego, const Action& action, State* next, EgoMotion* motion) const;
  void SampleFromMeasurement(abt::Rng& rng, State& state) const;
  void SortOrder(State& state) const;
  /// The other vehicles' step; action_dtheta is the heading offset the ego holds during it
  /// (a yielding follower sees the ego turn towards its lane).
  void StepOthers(const Ego& ego, double action_dtheta, const State& state, abt::Rng& rng,
                  State& next) const;
  // positions[i], headings[i]: phi and psi of vehicle i of `state`.
  // D(a, b), allowed to stop once it exceeds bound.
  double MeasuredDistance(const Observation& a, const Observation& b, double bound) const;
  void Observe(const State& state, const Vec2* positions, const Vec2* headings, abt::Rng& rng,
               Observation& observation) const;

  const Road* road_;
  LaneTables tables_;
  int target_lane_;
  double dt_;
  double ego_length_;
  double ego_width_;
  PomdpAbtParams params_;
  FastIdm idm_;
  std::vector<Action> actions_;
  double sin_dtheta_max_ = 0.0;
  std::vector<double> set_dthetas_;  // each action's Delta theta as configured (clamped) [rad]
  double dtheta_limit_ = 0.0;        // the vehicle's |Delta theta| limit [rad]
  double R_steer_ = 0.0;  // per rad^2
  // Standard deviations of the noise terms.
  double sigma_v_des_ = 0.0, sigma_accel_ = 0.0;
  double sigma_q_p_ = 0.0, sigma_q_v_ = 0.0;
  double sigma_r_p_ = 0.0, sigma_r_v_ = 0.0;
  std::vector<char> lane_ends_;  // per lane: ends and is not the target lane
  std::vector<double> stop_limit_;  // per lane: where the ego's centre must stop (+inf: nowhere)
  double max_braking_ = 0.0;        // the action set's strongest deceleration (> 0) [m/s^2]
  int strongest_set_braking_ = 0;   // index of the paper's set's strongest deceleration
  int first_brake_action_ = -1;     // index of actions.brake_mps2's first action (the brake
                                    // actions end the set), -1: none
  std::vector<char> target_neighbours_;  // per lane: a neighbour of the target lane
  // Per lane that ends next to the target lane: +1 if the target lane is on its left (d > 0),
  // -1 on its right, 0 otherwise; and where a change into the target lane is last allowed [m]
  // (the yielding drivers' zipper zone is measured to it).
  std::vector<int> yield_side_;
  std::vector<double> merge_deadline_;

  // The vehicle set of the current belief.
  int num_vehicles_ = 0;
  std::array<int, kMaxVehicles> track_ids_{};
  std::array<double, kMaxVehicles> lengths_{};
  std::array<double, kMaxVehicles> widths_{};
  std::array<double, kMaxVehicles> circle_bound_{};  // BoxesOverlap's circle test with the ego
  std::array<double, kMaxVehicles> v_des_{};  // IDM desired velocity of each vehicle [m/s]
  double ego_box_length_ = 0.0;  // the ego's rectangle with reward.collision_margin_m
  double ego_box_width_ = 0.0;
  bool updating_ = false;
  bool search_merges_all_ = false;  // observation.threshold_m is .inf

  MergeMeasurement measurement_;
  int measurement_time_ = 0;
  Ego root_ego_;
  int root_time_ = 0;
};

}  // namespace merge
