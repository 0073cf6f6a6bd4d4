#pragma once
// Typed parameters of the "pomdp_abt" planner (Kollarcik & Hanzalek, "POMDP-Based Trajectory
// Planning for On-Ramp Highway Merging", ../shared/reference/pomdp-onramp-merging-paper.tex).
// Every Table 1 value is the default; every coefficient can be overridden from YAML (that is
// what the ablations sweep). Angles are given in degrees in the file and stored in radians here.
// Settings the paper does not give are marked "not in the paper" with their reason; the
// paper-literal choice is crash_substeps: 1, collision_margin_m: 0, keep_target_lane: false,
// idm.v_des_from_speed: false.
//
//   params:
//     solver: {episodes: 10000, time_budget_ms: 0, depth: 10, particles: 1000, ucb_c: 200000,
//              discount: 1, episode_end: after_new_action, replenish_attempts_per_particle: 2,
//              threads: 1, episodes_include_reused: false}
//     observation: {threshold_m: .inf, velocity_weight_s: 1, update_threshold_m: 2}
//     actions: {a_mps2: [-1, -0.5, 0, 0.5, 1], dtheta_deg: [-2, -1, -0.5, 0, 0.5, 1, 2],
//               keep_target_lane: true, keep_stoppable: true, brake_mps2: -4, brake_from_mps2: 2,
//               brake_steers: true,
//               dtheta_reference_speed_mps: 12.5, brake_for_leader: false}
//     reward: {R_crash: 1e6, R_acc: 100, R_steer_per_deg2: 10, R_vel: 100, R_center: 500,
//              R_cst: 1000, R_end: 10000, R_dist: 500, R_h: 100, v_des_mps: 27.8,
//              min_time_left_s: 0.1, crash_substeps: 5, collision_margin_m: 0.3}
//     idm: {a_max_mps2: 1, a_min_mps2: -1, tau_s: 1.5, delta: 4, d_min_m: 1, v_des_mps: 27.8,
//           clip_desired_gap: false, v_des_from_speed: true, v_des_floor_mps: 1}
//     yielding: {enabled: false, probability: 1, yield_decel_mps2: {mean: 1.5, sd: 0.5, min: 0.5,
//                max: 3}, yield_range_m: 50, yield_max_speed_difference_mps: 5,
//                nose_in_offset_m: 0.3, nose_in_heading_deg: 0.5, zipper_zone_m: 50}
//     Sigma: {v_des_variance: 9, accel_variance: 0.04}
//     Q: {position_variance: 0, velocity_variance: 0}
//     R: {position_variance: 0.01, velocity_variance: 0.01, heading_variance: 0}
//     lane_probability: {distance_exponent: 4, heading_gain: 3, min_probability: 0.001}
//     belief: {max_vehicles: 10, rebuild_ego_error_m: 3, relevant_lanes_only: true,
//              update_share: 0.25}

#include <limits>
#include <string>
#include <vector>

#include "planners/pomdp_abt/solver/solver_params.h"
#include "utilities/sampling.h"
#include "utilities/yaml_fields.h"
#include "models/yielding.h"

namespace merge {

/// The ABT solver's settings (paper section 2.3, Table 1: c, N, n_ep, n_par, gamma).
struct PomdpAbtSolverSettings {
  /// n_ep: episodes per planning step; 0 = no episode limit: the call's budget (the smaller of
  /// the runner's and time_budget_ms) alone ends the search.
  int episodes = 10000;
  /// Wall-clock budget per planning step [ms]; 0 = none. With both set, whichever comes first
  /// (the time-budget mode: the number of episodes reached is in the stats).
  double time_budget_ms = 0.0;
  int depth = 10;           ///< N: maximal actions of an episode from the root
  int particles = 1000;     ///< n_par: particles the root is replenished to
  double ucb_c = 200000.0;  ///< c: UCB exploration constant [reward units]
  double discount = 1.0;    ///< gamma in (0, 1]
  /// Where episodes end (TAPIR's UCB search ends after the first untried action).
  abt::EpisodeEnd episode_end = abt::EpisodeEnd::kAfterNewAction;
  /// Root-parallel search (not in the paper; G. Chaslot, M. Winands, H. J. van den Herik,
  /// "Parallel Monte-Carlo Tree Search", CG 2008): `threads` independent trees, each with its own
  /// belief of n_par particles, its own random stream and n_ep / threads episodes, searched at
  /// once on TBB worker threads; the root actions' visits and mean returns are pooled and the
  /// best pooled mean is executed. 1 (default) = the paper's single tree, one thread. Run the
  /// experiment with -j 1 when threads > 1 (the runs already fill the cores).
  int threads = 1;
  /// With a reused subtree (only with a finite observation.threshold_m) the episodes already
  /// through the new root count towards `episodes` (TAPIR's time saving from reuse; not in the
  /// paper). false: every step runs n_ep new episodes.
  bool episodes_include_reused = false;
  /// Rejection-sampling attempts of the belief update per missing particle (not in the paper).
  /// 2, not 10: with Table 1's noise a propagated particle matches the real observation of
  /// every modelled vehicle within 2 m in 3-8 % of attempts, so 10 attempts per particle cost
  /// 10,000 model steps (a third of a planning call in scenario 2) to keep a few hundred
  /// particles that the measurement gives as well; 2 keep a fifth as many at a fifth of the
  /// cost, and the paper experiment's results did not change (README, "Speed").
  double replenish_attempts_per_particle = 2.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("episodes", &episodes, yaml::NonNegative());
    a->Visit("time_budget_ms", &time_budget_ms, yaml::NonNegative());
    a->Visit("depth", &depth, yaml::Positive());
    a->Visit("particles", &particles, yaml::Positive());
    a->Visit("ucb_c", &ucb_c, yaml::NonNegative());
    a->Visit("discount", &discount,
             yaml::Satisfies{[](double g) { return g > 0.0 && g <= 1.0; }, "a number in (0, 1]"});
    a->VisitEnum("episode_end", &episode_end,
                 std::vector<yaml::EnumName<abt::EpisodeEnd>>{
                     {"after_new_action", abt::EpisodeEnd::kAfterNewAction},
                     {"at_depth", abt::EpisodeEnd::kAtDepth}});
    a->Visit("replenish_attempts_per_particle", &replenish_attempts_per_particle,
             yaml::NonNegative());
    a->Visit("threads", &threads, yaml::InRange{1.0, 64.0});
    a->Visit("episodes_include_reused", &episodes_include_reused);
  }
};

/// How observations are compared (see merging_model.h, "Observation mapping").
struct PomdpAbtObservationSettings {
  /// The solver's mapping radius in the search tree [m]: an observation joins the nearest edge
  /// of its action node within this distance. .inf (default): one edge per action node.
  double threshold = std::numeric_limits<double>::infinity();
  /// Weight of the velocity difference in the distance [s]: a velocity difference counts as the
  /// position difference it makes over this time. Key velocity_weight_s.
  double velocity_weight = 1.0;
  /// The belief update keeps a propagated particle when its observation is within this distance
  /// of the real observation [m]. Key update_threshold_m.
  double update_threshold = 2.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("threshold_m", &threshold, yaml::NonNegative());
    a->Visit("velocity_weight_s", &velocity_weight, yaml::NonNegative());
    a->Visit("update_threshold_m", &update_threshold, yaml::NonNegative());
  }
};

/// The action set A = accelerations x heading offsets (paper Table 1: 5 x 7 = 35 actions).
struct PomdpAbtActionSettings {
  std::vector<double> accelerations = {-1.0, -0.5, 0.0, 0.5, 1.0};  ///< a_0 [m/s^2]
  /// Delta theta [rad]; key dtheta_deg in degrees.
  std::vector<double> dthetas = {
      yaml::DegreesToRadians(-2.0), yaml::DegreesToRadians(-1.0), yaml::DegreesToRadians(-0.5), 0.0,
      yaml::DegreesToRadians(0.5),  yaml::DegreesToRadians(1.0),  yaml::DegreesToRadians(2.0)};

  /// Not in the paper (TAPIR's "legal actions"; false gives the paper's unrestricted set): once
  /// the ego is in the target lane, only actions whose step keeps the ego's centre inside the
  /// target lane are tried. Without it the planner, closing in on a slower leader (the IDM model
  /// expects every vehicle to speed up towards v_des = 27.8 m/s), escaped into the next lane or
  /// onto the hard shoulder whenever the leader's noise made a crash likely, trusting the IDM
  /// followers there to brake for it -- replayed traffic does not (7 to 8 of 90 paper runs ended in
  /// such a collision after the merge). Key keep_target_lane.
  bool keep_target_lane = true;
  /// Not in the paper (false gives its unrestricted set): in a lane that ends (not the target
  /// lane), an action after which the ego could no longer stop before the lane's stop point at
  /// the set's strongest braking is not tried, unless the ego cannot stop already. Such an
  /// action ends in r_crash whatever follows; the search's values are means over its subtrees,
  /// so with a few thousand episodes (a search cut short by the call's budget) the crashes below
  /// every action made them all look alike and the planner drove on into a jammed lane's taper
  /// (tests/planners/planner_closed_loop_test.cc, JammedTargetLane). Key keep_stoppable.
  bool keep_stoppable = true;
  /// Not in the paper (issue 22; 0 gives the paper's set): one more action, this acceleration
  /// straight ahead (Delta theta 0) [m/s^2], clamped to the vehicle's a_min. The paper's
  /// strongest braking, -1 m/s^2, needs 200 m and 20 s to stop from 20 m/s: more than the
  /// 10-step horizon sees and more than a jammed acceleration lane has, so the planner found
  /// the lane's end only when no action of its set could avoid it and ran off the taper. The
  /// action is legal only in a lane that ends where stopping before the lane's stop point
  /// needs more than brake_from_mps2: elsewhere the set is the paper's. Key brake_mps2.
  double brake = -4.0;
  /// Where the brake action becomes legal [m/s^2 > 0]: stopping before the stop point would
  /// need a deceleration above this (a comfortable stop; with the paper's -1 m/s^2 the action
  /// was legal 200 m before the end at 20 m/s and the planner braked hard to let a vehicle
  /// pass in scenario 3). Key brake_from_mps2.
  double brake_from = 2.0;
  /// The brake acceleration with each of the set's heading offsets (one action per offset, all
  /// legal where the brake is); false: straight ahead only (Delta theta 0). In a taper the
  /// lane's centreline moves towards the target lane while the ego brakes, and an ego braking
  /// straight ahead at a constant offset d towards the target lane was carried into a queue
  /// standing there (JammedTargetLane with a search of 600 episodes). Key brake_steers.
  bool brake_steers = true;
  /// Not in the paper (issue 22; 0 gives its fixed offsets): when the ego's speed v at a planning
  /// call is below this [m/s], every heading offset of that call's search is scaled by
  /// dtheta_reference_speed / v, up to the vehicle's limit, so the lateral speed
  /// v sin(Delta theta) does not fall with the speed. Table 1's largest offset,
  /// 2 deg, moves the ego sideways at 0.87 m/s at 25 m/s but at 0.17 m/s at 5 m/s: 11 s to reach
  /// the lane line of a 3.75 m lane, longer than the search looks ahead, so in stop-and-go the
  /// planner waited on the acceleration lane (23 of the congested dev split's 36 reactive runs
  /// without a merge; 5 with this). Humans there steer at 10 deg and more. At and above
  /// this speed the offsets are the set's (the paper's scenarios run above it). Per call and not
  /// per model state: scaled per state, braking made the offsets grow within an episode and a
  /// stop before a jammed lane's end looked worse than driving into the queue. Key
  /// dtheta_reference_speed_mps.
  double dtheta_reference_speed = 12.5;
  /// Not in the paper (issue 22; false: the brake action serves the lane's end only): the brake
  /// action is also legal where the closing speed on the nearest vehicle ahead in the ego's lane
  /// cannot be shed within the gap at brake_from_mps2: in stop-and-go a leader brakes from
  /// 10 m/s to a stop within seconds, more than the paper's -1 m/s^2 at 1 Hz can follow. Alone it
  /// changed the congested dev split within noise; with yielding it is part of
  /// pomdp_abt_congestion (README). Key brake_for_leader.
  bool brake_for_leader = false;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("keep_target_lane", &keep_target_lane);
    a->Visit("keep_stoppable", &keep_stoppable);
    a->Visit("dtheta_reference_speed_mps", &dtheta_reference_speed, yaml::NonNegative());
    a->Visit("brake_for_leader", &brake_for_leader);
    a->Visit("brake_mps2", &brake, yaml::InRange{-20.0, 0.0});
    a->Visit("brake_from_mps2", &brake_from, yaml::Positive());
    a->Visit("brake_steers", &brake_steers);
    a->Visit("a_mps2", &accelerations, yaml::NonEmpty());
    // A list of angles: given in degrees, stored in radians. FormatDegrees gives the shortest
    // degree text that maps back exactly, so writing and reading again is lossless.
    std::vector<double> degrees;
    degrees.reserve(dthetas.size());
    for (double radians : dthetas) degrees.push_back(std::stod(yaml::FormatDegrees(radians)));
    a->Visit("dtheta_deg", &degrees, yaml::NonEmpty(), yaml::InRange{-45.0, 45.0});
    dthetas.clear();
    for (double value : degrees) dthetas.push_back(yaml::DegreesToRadians(value));
  }
};

/// The reward function's coefficients (paper section "Reward Function and Heuristics").
struct PomdpAbtRewardSettings {
  double R_crash = 1000000.0;  ///< crash / bounds-exceeded penalty
  double R_acc = 100.0;        ///< acceleration weight [1/(m/s^2)^2]
  /// Steering weight per square degree (Table 1: 10 (180/pi)^2 per rad^2 = 10 per deg^2); key
  /// R_steer_per_deg2. SteerWeight() gives it per rad^2.
  double R_steer_per_deg2 = 10.0;
  double R_vel = 100.0;     ///< velocity weight
  double R_center = 500.0;  ///< centreline weight [1/m^2]
  double R_cst = 1000.0;    ///< wrong-lane constant penalty per step
  double R_end = 10000.0;   ///< wrong-lane end-of-lane weight
  double R_dist = 500.0;    ///< wrong-lane distance weight [1/m^2]
  double R_h = 100.0;       ///< heuristic weight [1/s]
  double v_des = 27.8;      ///< reference velocity of r_vel [m/s], key v_des_mps
  /// Guard of r_change's 1/t_left (not in the paper): t_left = (l - p) / v is floored at this
  /// value [s], so the term stays finite at and past the end of the lane. Key min_time_left_s.
  double min_time_left = 0.1;
  /// Instants per step at which r_crash tests for collision (not in the paper, whose test is at
  /// the step instants only: 1). The simulator checks every frame, and a vehicle passing at a few
  /// m/s can overlap the laterally moving ego between two 1 s instants; with m > 1 the step
  /// from s^k also tests t_k + j dt / m, j = 1 .. m - 1, on the linearly interpolated motion.
  int crash_substeps = 5;
  /// Safety margin of r_crash's collision test [m] (not in the paper: 0 is its exact overlap):
  /// the ego's rectangle is enlarged by this on every side. The model puts every vehicle on its
  /// lane's centreline; recorded vehicles keep within about 0.3 m of it (99th percentile 0.26 m
  /// of the shipped recordings' lane-keeping samples in the target lane), and without a margin
  /// the planner squeezed past a passing vehicle with centimetres to spare in the model and
  /// touched it in the simulation. Key collision_margin_m.
  double collision_margin = 0.3;
  /// Not in the paper (issue 22; false is its heuristic): the heuristic h(s) also counts
  /// r_crash when the ego is in a lane that ends (not the target lane) and cannot stop before
  /// the lane's stop point (simulation/lane_end_guard.h: where the taper gets narrower than the
  /// ego) braking at the action set's strongest deceleration. Episodes end after the first new
  /// action, mostly a few steps deep, so without it a state already doomed to run off the lane
  /// looked as good as any until the crash came within the episode. Key lane_end_stop.
  bool lane_end_stop = true;

  /// R_steer per rad^2.
  double SteerWeight() const {
    return R_steer_per_deg2 / (yaml::kRadiansPerDegree * yaml::kRadiansPerDegree);
  }

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("R_crash", &R_crash, yaml::NonNegative(), yaml::Finite());
    a->Visit("R_acc", &R_acc, yaml::NonNegative(), yaml::Finite());
    a->Visit("R_steer_per_deg2", &R_steer_per_deg2, yaml::NonNegative(), yaml::Finite());
    a->Visit("R_vel", &R_vel, yaml::NonNegative(), yaml::Finite());
    a->Visit("R_center", &R_center, yaml::NonNegative(), yaml::Finite());
    a->Visit("R_cst", &R_cst, yaml::NonNegative(), yaml::Finite());
    a->Visit("R_end", &R_end, yaml::NonNegative(), yaml::Finite());
    a->Visit("R_dist", &R_dist, yaml::NonNegative(), yaml::Finite());
    a->Visit("R_h", &R_h, yaml::NonNegative(), yaml::Finite());
    a->Visit("v_des_mps", &v_des, yaml::Positive(), yaml::Finite());
    a->Visit("min_time_left_s", &min_time_left, yaml::Positive(), yaml::Finite());
    a->Visit("crash_substeps", &crash_substeps, yaml::InRange{1.0, 100.0});
    a->Visit("collision_margin_m", &collision_margin, yaml::InRange{0.0, 5.0});
    a->Visit("lane_end_stop", &lane_end_stop);
  }
};

/// IDM of the other vehicles (paper eq. IDM, Table 1).
struct PomdpAbtIdmSettings {
  double a_max = 1.0;   ///< [m/s^2], key a_max_mps2
  double a_min = -1.0;  ///< [m/s^2] (< 0), key a_min_mps2
  double tau = 1.5;     ///< time headway [s], key tau_s
  double delta = 4.0;   ///< acceleration exponent, key delta
  double d_min = 1.0;   ///< minimal distance [m], key d_min_m
  double v_des = 27.8;  ///< desired velocity [m/s], key v_des_mps
  /// Not in the paper (see IdmParams::clip_desired_gap); false = the paper's form.
  bool clip_desired_gap = false;
  /// Not in the paper (false: every vehicle's desired velocity is v_des_mps, Table 1's 27.8 m/s,
  /// the ego's reward velocity keeps it either way). When true, each vehicle's desired velocity
  /// is its measured speed along its most probable lane at the current planning call (at least
  /// 1 m/s), omega1 ~ N(0, Sigma_11) still added: the paper's "variance in desired velocity values
  /// for different drivers" centred on what the driver is seen to do. With 27.8 m/s for everyone
  /// the model expects a leader at 22.5 m/s to speed up by about 0.6 m/s^2; the planner (which
  /// looks about three steps ahead at Table 1's budget) then closed in on such leaders after the
  /// merge until braking at -1 m/s^2 came too late (2 of 90 paper runs; 0 of 360 with this).
  /// Key v_des_from_speed.
  bool v_des_from_speed = true;
  /// The floor of that measured desired velocity [m/s] (issue 22; 1 m/s before). A vehicle
  /// standing in a queue is not a driver who wants to stand: with its measured speed as v_des
  /// the model predicts stop-and-go traffic to stay where it is. Key v_des_floor_mps.
  double v_des_floor = 1.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("a_max_mps2", &a_max, yaml::Positive());
    a->Visit("a_min_mps2", &a_min,
             yaml::Satisfies{[](double v) { return v < 0.0; }, "a number < 0"});
    a->Visit("tau_s", &tau, yaml::NonNegative());
    a->Visit("delta", &delta, yaml::Positive());
    a->Visit("d_min_m", &d_min, yaml::NonNegative());
    a->Visit("v_des_mps", &v_des, yaml::Positive());
    a->Visit("clip_desired_gap", &clip_desired_gap);
    a->Visit("v_des_from_speed", &v_des_from_speed);
    a->Visit("v_des_floor_mps", &v_des_floor, yaml::Positive());
  }
};

/// Followers that yield to the ego (issue 22; not in the paper, whose IDM drivers follow only a
/// leader in their own lane: enabled: false). In congestion a human merges into a gap that the
/// follower opens by braking once the merger noses in; a model whose followers cannot do that
/// predicts no gap ever opens, and the planner waits at the lane's end or forces its way in.
/// With `enabled`, a modelled vehicle in the target lane behind the ego, while the ego is in a
/// lane next to it that ends, yields as the reactive traffic's drivers do
/// (models/yielding.h, the same test and defaults): when the ego signals (noses in by
/// nose_in_offset_m or nose_in_heading_deg towards the target lane, with the held or the chosen
/// heading offset, or is within zipper_zone_m of where its lane ends), is within yield_range_m
/// ahead, not more than yield_max_speed_difference_mps slower, and the speed difference can be
/// shed within the gap at the driver's yield deceleration; then the driver's IDM also follows
/// the ego, braking at most at that deceleration. Whether and how hard a driver yields is part of
/// the hidden state: each particle draws, per vehicle, with `probability` a deceleration from
/// yield_decel_mps2, else none (a driver who does not yield); the belief update's rejection
/// sampling keeps the particles whose drivers brake as the measured ones do.
struct PomdpAbtYieldingSettings {
  bool enabled = false;
  /// Share of drivers who yield at all [0, 1].
  double probability = 1.0;
  /// The yield deceleration of a yielding driver [m/s^2 > 0], key yield_decel_mps2 (the reactive
  /// traffic's default distribution).
  ClampedNormalDistribution decel{1.5, 0.5, 0.5, 3.0};
  YieldingSettings conditions;  ///< keys yield_range_m ... zipper_zone_m
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("enabled", &enabled);
    a->Visit("probability", &probability, yaml::InRange{0.0, 1.0});
    a->Visit("yield_decel_mps2", &decel);
    conditions.SerializeFields(a);
  }
};

/// Sigma = diag(v_des_variance, accel_variance): the IDM noise [omega1, omega2] (Table 1:
/// diag(9, 0.04)).
struct PomdpAbtSigmaSettings {
  double v_des_variance = 9.0;   ///< var(omega1) [(m/s)^2]
  double accel_variance = 0.04;  ///< var(omega2) [(m/s^2)^2]
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("v_des_variance", &v_des_variance, yaml::NonNegative());
    a->Visit("accel_variance", &accel_variance, yaml::NonNegative());
  }
};

/// Q = diag(position_variance, velocity_variance): the single-mass model noise [nu1, nu2]
/// (Table 1: 0).
struct PomdpAbtQSettings {
  double position_variance = 0.0;  ///< var(nu1) [m^2]
  double velocity_variance = 0.0;  ///< var(nu2) [(m/s)^2]
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("position_variance", &position_variance, yaml::NonNegative());
    a->Visit("velocity_variance", &velocity_variance, yaml::NonNegative());
  }
};

/// R = diag(position, velocity, heading) variances of the observation noise zeta, each applied
/// to both components of the measured vector (Table 1: diag(0.01, 0.01, 0)).
struct PomdpAbtRSettings {
  double position_variance = 0.01;  ///< [m^2]
  double velocity_variance = 0.01;  ///< [(m/s)^2]
  /// [-]; the heading part of z is not used by the observation mapping (see the model header),
  /// so this value only has to be valid.
  double heading_variance = 0.0;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("position_variance", &position_variance, yaml::NonNegative());
    a->Visit("velocity_variance", &velocity_variance, yaml::NonNegative());
    a->Visit("heading_variance", &heading_variance, yaml::NonNegative());
  }
};

/// The lane likelihoods f1 = exp(-(D / w)^distance_exponent), f2 = exp(heading_gain (alpha - 1))
/// (paper section "Observation Model"; w is the lane's half width, see the model header).
struct PomdpAbtLaneProbabilitySettings {
  double distance_exponent = 4.0;
  double heading_gain = 3.0;
  /// Lanes with P(i, mu) below this are dropped (and the rest renormalised) [-].
  double min_probability = 1e-3;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("distance_exponent", &distance_exponent, yaml::Positive());
    a->Visit("heading_gain", &heading_gain, yaml::NonNegative());
    a->Visit("min_probability", &min_probability, yaml::InRange{0.0, 0.5});
  }
};

/// How the planner keeps its belief between planning calls.
struct PomdpAbtBeliefSettings {
  /// At most this many measured vehicles are modelled, the nearest to the ego (<= kMaxVehicles;
  /// not in the paper, whose scenarios have at most 11 in range). 10, not 24: a model step costs
  /// about linearly in the vehicles, and on the suite's dev split (1 run) 24 / 16 / 12 / 10 / 8
  /// vehicles gave 35 / 35 / 36 / 39 / 33 % success with run p95 plan times of 42 / 33 / 29 /
  /// 27 / 26 ms (median over runs; before relevant_lanes_only) -- the vehicles beyond the
  /// nearest ten did not change the plans' quality, only their cost.
  int max_vehicles = 10;
  /// The tree is dropped and the belief rebuilt from the measurement when the ego's measured
  /// position is farther than this from the model's one-step prediction of it [m] (the previous
  /// observation does not continue: e.g. a new run or a teleported ego). Key rebuild_ego_error_m.
  double rebuild_ego_error = 3.0;
  /// The belief update's rejection sampling stops at this share of the call's budget (not in the
  /// paper: the budget covers the whole call); the particles still missing then come from the
  /// measurement, as when the attempts run out. At Table 1's settings (no time budget, 1 s
  /// period) the attempt cap, solver.replenish_attempts_per_particle, ends it long before.
  double update_share = 0.25;
  /// Only vehicles with a lane hypothesis on the ego's lane, the target lane or a neighbour of
  /// the target lane are modelled (not in the paper). In the paper's model another vehicle keeps
  /// its lane and follows a leader of its own lane, so one two lanes beyond the target lane can
  /// never lead, follow, cut in or meet the ego: modelling it costs model steps and, with
  /// max_vehicles, takes a place from a relevant vehicle.
  bool relevant_lanes_only = true;
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("max_vehicles", &max_vehicles, yaml::InRange{0.0, 24.0});
    a->Visit("rebuild_ego_error_m", &rebuild_ego_error, yaml::Positive());
    a->Visit("relevant_lanes_only", &relevant_lanes_only);
    a->Visit("update_share", &update_share,
             yaml::Satisfies{[](double x) { return x > 0.0 && x <= 1.0; }, "a number in (0, 1]"});
  }
};

struct PomdpAbtParams {
  PomdpAbtSolverSettings solver;
  PomdpAbtObservationSettings observation;
  PomdpAbtActionSettings actions;
  PomdpAbtRewardSettings reward;
  PomdpAbtIdmSettings idm;
  PomdpAbtYieldingSettings yielding;
  PomdpAbtSigmaSettings sigma;
  PomdpAbtQSettings q;
  PomdpAbtRSettings r;
  PomdpAbtLaneProbabilitySettings lane_probability;
  PomdpAbtBeliefSettings belief;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("solver", &solver);
    a->Visit("observation", &observation);
    a->Visit("actions", &actions);
    a->Visit("reward", &reward);
    a->Visit("idm", &idm);
    a->Visit("yielding", &yielding);
    a->Visit("Sigma", &sigma);
    a->Visit("Q", &q);
    a->Visit("R", &r);
    a->Visit("lane_probability", &lane_probability);
    a->Visit("belief", &belief);
  }

  /// The generic solver's parameters.
  abt::SolverParams Solver() const;

  /// True if every field satisfies the constraints of Serialize (for params built in code) and
  /// the solver accepts them; otherwise false with *error naming the field.
  bool IsValid(std::string* error = nullptr) const;
};

}  // namespace merge
