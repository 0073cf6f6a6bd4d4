// The POMDP model's step (merging_model.h): the transition of the ego and the other vehicles, the
// observation, the paper's reward and heuristic, the distance between observations and which
// actions are legal. The search's hot path, kept in one translation unit so that it inlines.
#include "planners/pomdp_abt/merging_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "models/collision.h"
#include "planners/pomdp_abt/paper_reward.h"
#include "simulation/lane_end_guard.h"

namespace merge {
namespace {

// v_0 is floored at this speed in the heuristic's time estimate [m/s].
constexpr double kHeuristicMinSpeed = 0.1;
constexpr double kInf = std::numeric_limits<double>::infinity();

// `heading` (a unit vector) turned counter-clockwise by the angle whose cos / sin are given.
Vec2 Rotated(const Vec2& heading, double c, double s) {
  return Vec2(c * heading.x() - s * heading.y(), s * heading.x() + c * heading.y());
}

}  // namespace

// ---- Transition ---------------------------------------------------------------------------------

void MergingModel::StepEgoOf(const Ego& ego, const Action& action, State* next,
                             EgoMotion* motion) const {
  const Lane& lane = road_->lane(ego.lane);
  // p_hat = p + v cos(dtheta) / (1 - d kappa(p)) dt,  d_hat = d + v sin(dtheta) dt
  const double scale = std::max(1.0 - ego.d * lane.CurvatureFast(ego.p), kMinFrenetScale);
  const double p_hat = ego.p + ego.v * action.cos_dtheta / scale * dt_;
  const double d_hat = ego.d + ego.v * action.sin_dtheta * dt_;
  motion->p_hat = p_hat;
  motion->d_hat = d_hat;
  next->p0 = p_hat;
  next->d0 = d_hat;
  next->v0 = std::max(0.0, ego.v + action.a * dt_);  // v' = v + a dt, clamped at 0
  next->lane0 = ego.lane;
  // modelEgoFirst..Last: lane change when |d_hat| exceeds the half width and mu has a
  // neighbour on that side at p_hat into which a change is allowed.
  const double half_width = 0.5 * lane.WidthFast(p_hat);
  int target = -1;
  if (d_hat > half_width) {
    target = tables_.ChangeTarget(ego.lane, Side::kLeft, p_hat);
  } else if (-d_hat > half_width) {
    target = tables_.ChangeTarget(ego.lane, Side::kRight, p_hat);
  }
  if (target >= 0) {
    const LanePoint mapped = tables_.Map(ego.lane, p_hat, d_hat, target);
    next->p0 = mapped.p;
    next->d0 = mapped.d;
    next->lane0 = target;
  }
}

void MergingModel::StepOthers(const Ego& ego, double action_dtheta, const State& state,
                              abt::Rng& rng, State& next) const {
  const int n = num_vehicles_;
  // The ego as a merger the target lane's drivers may yield to: it signals (yielding.h) from a
  // lane that ends next to the target lane. Its position on the target lane is mapped once.
  const YieldingSettings& yielding = params_.yielding.conditions;
  MergerView merger;
  bool ego_signals = false;
  double ego_on_target = 0.0;
  if (params_.yielding.enabled && ego.lane != target_lane_) {
    const auto k = static_cast<std::size_t>(ego.lane);
    const int side = yield_side_[k];
    if (side != 0) {
      merger.v = ego.v;
      merger.toward_offset = side * ego.d;
      merger.toward_heading = std::max(side * ego.dtheta, side * action_dtheta);
      merger.to_lane_end = merge_deadline_[k] - (ego.p + 0.5 * ego_length_);
      ego_signals = MergerSignals(merger, yielding);
      if (ego_signals) ego_on_target = tables_.Map(ego.lane, ego.p, ego.d, target_lane_).p;
    }
  }
  for (int j = 0; j < n; ++j) {
    const std::uint8_t i = state.order[static_cast<std::size_t>(j)];
    const int lane = state.lane[i];
    const double p = state.p[i];
    const double v = state.v[i];
    const double half_length = 0.5 * lengths_[i];
    // Leader: the next vehicle of the (lane, p) order if it is in the same lane ...
    double gap = kIdmFreeRoadGap;
    double v_lead = 0.0;
    double lead_p = kInf;
    if (j + 1 < n) {
      const std::uint8_t k = state.order[static_cast<std::size_t>(j + 1)];
      if (state.lane[k] == lane) {
        lead_p = state.p[k];
        gap = lead_p - p - half_length - 0.5 * lengths_[k];
        v_lead = state.v[k];
      }
    }
    // ... or the ego, once it is in this lane ahead of the vehicle and nearer.
    if (ego.lane == lane && ego.p > p && ego.p < lead_p) {
      gap = ego.p - p - half_length - 0.5 * ego_length_;
      v_lead = ego.v;
    }
    // eq. IDM with [omega1, omega2] ~ N(0, Sigma)
    const double omega1 = sigma_v_des_ > 0.0 ? sigma_v_des_ * rng.Gaussian() : 0.0;
    const double omega2 = sigma_accel_ > 0.0 ? sigma_accel_ * rng.Gaussian() : 0.0;
    double a = idm_.Acceleration(v, v_lead, gap, v_des_[i], omega1, omega2);
    // A driver of the target lane who yields to the ego also follows it (yielding.h).
    if (ego_signals && lane == target_lane_ && state.yield_decel[i] > 0) {
      merger.gap = ego_on_target - p - half_length - 0.5 * ego_length_;
      const double decel = kYieldDecelUnit * state.yield_decel[i];
      if (Yields(v, decel, merger, yielding)) {
        a = std::min(a, std::max(idm_.Acceleration(v, ego.v, merger.gap, v_des_[i], omega1, omega2),
                                 -decel));
      }
    }
    // eqs. modelNonEgoFirst..Last with [nu1, nu2] ~ N(0, Q)
    const double nu1 = sigma_q_p_ > 0.0 ? sigma_q_p_ * rng.Gaussian() : 0.0;
    const double nu2 = sigma_q_v_ > 0.0 ? sigma_q_v_ * rng.Gaussian() : 0.0;
    const NonEgoState moved = StepNonEgo(NonEgoState{p, v, lane}, a, dt_, nu1, nu2);
    next.p[i] = static_cast<float>(moved.p);
    next.v[i] = static_cast<float>(moved.v);
    next.lane[i] = static_cast<std::int8_t>(lane);
    next.order[static_cast<std::size_t>(j)] = i;
    if (params_.yielding.enabled) next.yield_decel[i] = state.yield_decel[i];
  }
  SortOrder(next);
}

void MergingModel::Observe(const State& state, const Vec2* positions, const Vec2* headings,
                           abt::Rng& rng, Observation& z) const {
  // eq. measurement_model: z_i = [phi(p_i), v_i psi(p_i), psi(p_i)] + zeta (heading not stored)
  for (int i = 0; i < num_vehicles_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    double x = positions[k].x(), y = positions[k].y();
    double vx = state.v[k] * headings[k].x(), vy = state.v[k] * headings[k].y();
    if (sigma_r_p_ > 0.0) {
      x += sigma_r_p_ * rng.Gaussian();
      y += sigma_r_p_ * rng.Gaussian();
    }
    if (sigma_r_v_ > 0.0) {
      vx += sigma_r_v_ * rng.Gaussian();
      vy += sigma_r_v_ * rng.Gaussian();
    }
    z.x[k] = static_cast<float>(x);
    z.y[k] = static_cast<float>(y);
    z.vx[k] = static_cast<float>(vx);
    z.vy[k] = static_cast<float>(vy);
  }
}

abt::StepResult MergingModel::Step(const State& state, int action_index, abt::Rng& rng, State& next,
                                   Observation& observation) {
  const Action& action = actions_[static_cast<std::size_t>(action_index)];
  const Ego ego = StartEgo(state);
  EgoMotion motion;
  StepEgoOf(ego, action, &next, &motion);
  next.dtheta = action.dtheta;
  next.time = state.time + 1;
  StepOthers(ego, action.dtheta, state, rng, next);
  observation.kind = updating_ ? ObservationKind::kUpdate : ObservationKind::kSearch;
  // With one observation edge per action node (search threshold .inf) a search observation is
  // never read (ObservationDistance returns 0 for two search observations without looking at
  // them), so its noisy measurement is generated only where it is compared: in the belief
  // update, or with a finite search threshold. That saves four of the six normal draws per
  // vehicle and step.
  const bool observe = updating_ || !search_merges_all_;
  std::array<Vec2, kMaxVehicles> positions;
  std::array<Vec2, kMaxVehicles> headings;
  for (int i = 0; i < num_vehicles_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Lane& lane = road_->lane(next.lane[k]);
    positions[k] = lane.PositionFast(next.p[k]);
    if (observe) headings[k] = lane.HeadingFast(next.p[k]);
  }
  const bool crashed = OutOfBounds(ego, action.dtheta) ||
                       CollidesDuring(ego, motion, action.dtheta, state, next, positions.data());
  abt::StepResult result;
  result.reward = RewardOf(ego, action, crashed);
  if (observe) Observe(next, positions.data(), headings.data(), rng, observation);
  return result;
}

EgoState MergingModel::PredictEgo(const EgoState& ego, int action) const {
  State next;
  EgoMotion motion;
  StepEgoOf(Ego{ego.p, ego.d, ego.v, 0.0, ego.lane}, actions_.at(static_cast<std::size_t>(action)),
            &next, &motion);
  return EgoState{next.p0, next.d0, next.v0, next.lane0};
}

void MergingModel::StepEgo(const State& state, const Action& action, State* next) const {
  EgoMotion motion;
  StepEgoOf(EgoOf(state), action, next, &motion);
}

// ---- Reward and heuristic -----------------------------------------------------------------------

bool MergingModel::OutOfBounds(const Ego& ego, double dtheta) const {
  const Lane& lane = road_->lane(ego.lane);
  // The paper's bound test, on a side without a neighbour lane (models/collision.h).
  const bool left_bounded = !tables_.HasNeighbor(ego.lane, Side::kLeft, ego.p);
  const bool right_bounded = !tables_.HasNeighbor(ego.lane, Side::kRight, ego.p);
  if ((left_bounded || right_bounded) &&
      CheckLaneBounds(ego.d, dtheta, ego_length_, ego_width_, lane.WidthFast(ego.p), left_bounded,
                      right_bounded) != RoadBound::kInside) {
    return true;
  }
  // The end of a lane that ends (not the target lane): the simulator's off-road rule.
  return lane_ends_[static_cast<std::size_t>(ego.lane)] && ego.p >= lane.length() - 1e-6;
}

bool MergingModel::CannotStop(const Ego& ego, double braking) const {
  const double limit = stop_limit_[static_cast<std::size_t>(ego.lane)];
  if (!std::isfinite(limit)) return false;
  if (braking <= 0.0) return ego.p > limit;
  return ego.p + ModelStopDistance(ego.v, braking) > limit;
}

double MergingModel::ModelStopDistance(double v, double braking) const {
  // The model's ego steps p' = p + v dt, v' = max(0, v - b dt): the distance is dt times the
  // sum of the n positive speeds v - k b dt, k < n = ceil(v / (b dt)). That is about
  // v^2 / (2 b) + v dt / 2: the continuous v^2 / (2 b) is short by 7.5 m from 15 m/s at 1 s
  // steps, and a stop it admitted ran off the taper in the model's own steps.
  if (!(v > 0.0)) return 0.0;
  const double dv = braking * dt_;
  const double n = std::ceil(v / dv - 1e-12);
  return dt_ * (n * v - dv * n * (n - 1.0) / 2.0);
}

bool MergingModel::LeaderNeedsBraking(const Ego& ego, const State& state, double braking) const {
  // The nearest vehicle ahead in the ego's lane, and the deceleration that sheds the closing
  // speed within the bumper gap (the same kinematics as the lane end's).
  double gap = kInf;
  double v_lead = 0.0;
  for (int i = 0; i < num_vehicles_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (state.lane[k] != ego.lane || !(state.p[k] > ego.p)) continue;
    const double g = state.p[k] - ego.p - 0.5 * (lengths_[k] + ego_length_);
    if (g < gap) {
      gap = g;
      v_lead = state.v[k];
    }
  }
  if (!std::isfinite(gap) || !(ego.v > v_lead)) return false;
  const double dv = ego.v - v_lead;
  return dv * dv > 2.0 * braking * std::max(gap, 0.0);
}

bool MergingModel::CollidesAt(const Ego& ego, double dtheta, const State& state) const {
  const Lane& lane = road_->lane(ego.lane);
  const Vec2 heading = lane.HeadingFast(ego.p);
  const Vec2 centre = lane.PositionFast(ego.p) + ego.d * Vec2(-heading.y(), heading.x());
  bool have_box = false;
  AxisBox ego_box;
  for (int i = 0; i < num_vehicles_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Lane& other_lane = road_->lane(state.lane[k]);
    const Vec2 other = other_lane.PositionFast(state.p[k]);
    if ((other - centre).squaredNorm() > circle_bound_[k]) continue;
    if (!have_box) {
      ego_box = AxisBox{centre, Rotated(heading, std::cos(dtheta), std::sin(dtheta)),
                        ego_box_length_, ego_box_width_};
      have_box = true;
    }
    const AxisBox box{other, other_lane.HeadingFast(state.p[k]), lengths_[k], widths_[k]};
    if (BoxesOverlap(ego_box, box)) return true;
  }
  return false;
}

bool MergingModel::CollidesDuring(const Ego& ego, const EgoMotion& motion, double dtheta,
                                  const State& state, const State& next,
                                  const Vec2* next_positions) const {
  const int m = params_.reward.crash_substeps;
  if (m <= 1) return CollidesAt(ego, dtheta, state);
  const Lane& lane = road_->lane(ego.lane);
  const Vec2 ego_start = lane.ToGlobalFast(ego.p, ego.d);
  const Vec2 ego_end = lane.ToGlobalFast(motion.p_hat, motion.d_hat);
  // The ego's pose at each instant, computed once for the vehicles that pass the pre-test.
  constexpr int kMaxSubsteps = 16;
  std::array<Vec2, kMaxSubsteps> ego_centre;
  std::array<Vec2, kMaxSubsteps> ego_heading;
  bool ego_poses_ready = false;
  bool have_rotation = false;  // cos / sin of dtheta, once per call, when a box test needs them
  double cos_dtheta = 1.0, sin_dtheta = 0.0;
  const int cached = std::min(m, kMaxSubsteps);
  for (int i = 0; i < num_vehicles_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Lane& other_lane = road_->lane(state.lane[k]);
    const Vec2 other_start = other_lane.PositionFast(state.p[k]);
    // Pre-test on the straight-line relative motion: the closest approach over the step.
    const Vec2 r0 = other_start - ego_start;
    const Vec2 dr = (next_positions[k] - ego_end) - r0;
    const double dr2 = dr.squaredNorm();
    const double tau = dr2 > 0.0 ? std::clamp(-r0.dot(dr) / dr2, 0.0, 1.0) : 0.0;
    // Margin for the curvature of the paths between the instants (well below 1 m on highways).
    const double bound = std::sqrt(circle_bound_[k]) + 1.0;
    if ((r0 + tau * dr).squaredNorm() > bound * bound) continue;
    if (!ego_poses_ready) {
      for (int j = 0; j < cached; ++j) {
        const double f = static_cast<double>(j) / m;
        const double p = ego.p + f * (motion.p_hat - ego.p);
        const double d = ego.d + f * (motion.d_hat - ego.d);
        ego_heading[static_cast<std::size_t>(j)] = lane.HeadingFast(p);
        const Vec2& h = ego_heading[static_cast<std::size_t>(j)];
        ego_centre[static_cast<std::size_t>(j)] = lane.PositionFast(p) + d * Vec2(-h.y(), h.x());
      }
      ego_poses_ready = true;
    }
    for (int j = 0; j < m; ++j) {
      const double f = static_cast<double>(j) / m;
      Vec2 heading, centre;
      if (j < cached) {
        heading = ego_heading[static_cast<std::size_t>(j)];
        centre = ego_centre[static_cast<std::size_t>(j)];
      } else {
        const double p = ego.p + f * (motion.p_hat - ego.p);
        const double d = ego.d + f * (motion.d_hat - ego.d);
        heading = lane.HeadingFast(p);
        centre = lane.PositionFast(p) + d * Vec2(-heading.y(), heading.x());
      }
      const double q = state.p[k] + f * (next.p[k] - state.p[k]);
      const Vec2 other = other_lane.PositionFast(q);
      if ((other - centre).squaredNorm() > circle_bound_[k]) continue;
      if (!have_rotation) {
        cos_dtheta = std::cos(dtheta);
        sin_dtheta = std::sin(dtheta);
        have_rotation = true;
      }
      const AxisBox ego_box{centre, Rotated(heading, cos_dtheta, sin_dtheta), ego_box_length_,
                            ego_box_width_};
      const AxisBox box{other, other_lane.HeadingFast(q), lengths_[k], widths_[k]};
      if (BoxesOverlap(ego_box, box)) return true;
    }
  }
  return false;
}

bool MergingModel::CrashedOf(const Ego& ego, const State& state, double dtheta) const {
  return OutOfBounds(ego, dtheta) || CollidesAt(ego, dtheta, state);
}

double MergingModel::DesiredLaneOffsetOf(const Ego& ego) const {
  if (ego.lane == target_lane_) return ego.d;
  return tables_.Map(ego.lane, ego.p, ego.d, target_lane_).d;
}

double MergingModel::RewardOf(const Ego& ego, const Action& action, bool crashed) const {
  const PomdpAbtRewardSettings& w = params_.reward;
  const double change = ego.lane == target_lane_
                            ? 0.0
                            : LaneChangePenalty(w, ego.p, ego.v, road_->lane(ego.lane).length(),
                                                DesiredLaneOffsetOf(ego));
  return PaperReward(w, R_steer_, ego.v, action.a, action.dtheta, crashed, change, ego.d);
}

double MergingModel::HeuristicOf(const Ego& ego, const State& state) const {
  const double d_des = DesiredLaneOffsetOf(ego);
  const double v = std::max(ego.v, kHeuristicMinSpeed);
  double h = -params_.reward.R_h * std::abs(d_des / (v * sin_dtheta_max_));
  const bool doomed = params_.reward.lane_end_stop && CannotStop(ego, max_braking_);
  if (doomed || CrashedOf(ego, state, ego.dtheta)) {
    h -= params_.reward.R_crash;
  }
  return h;
}

double MergingModel::Heuristic(const State& state) { return HeuristicOf(StartEgo(state), state); }

double MergingModel::Reward(const State& state, int action, const State& next) const {
  return RewardOf(EgoOf(state), actions_.at(static_cast<std::size_t>(action)),
                  CrashedDuring(state, action, next));
}
bool MergingModel::CrashedDuring(const State& state, int action, const State& next) const {
  const Action& a = actions_.at(static_cast<std::size_t>(action));
  const Ego ego = EgoOf(state);
  State scratch;
  EgoMotion motion;
  StepEgoOf(ego, a, &scratch, &motion);
  std::array<Vec2, kMaxVehicles> positions;
  for (int i = 0; i < num_vehicles_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    positions[k] = road_->lane(next.lane[k]).PositionFast(next.p[k]);
  }
  return OutOfBounds(ego, a.dtheta) ||
         CollidesDuring(ego, motion, a.dtheta, state, next, positions.data());
}
double MergingModel::HeuristicOf(const State& state) const {
  return HeuristicOf(EgoOf(state), state);
}
bool MergingModel::Crashed(const State& state, double dtheta) const {
  return CrashedOf(EgoOf(state), state, dtheta);
}
double MergingModel::DesiredLaneOffset(const State& state) const {
  return DesiredLaneOffsetOf(EgoOf(state));
}

// ---- Observation mapping ------------------------------------------------------------------------

double MergingModel::MeasuredDistance(const Observation& a, const Observation& b,
                                      double bound) const {
  const float weight = static_cast<float>(params_.observation.velocity_weight);
  const float limit = static_cast<float>(bound);
  float distance = 0.0f;
  for (int i = 0; i < num_vehicles_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const float dx = a.x[k] - b.x[k], dy = a.y[k] - b.y[k];
    const float dvx = a.vx[k] - b.vx[k], dvy = a.vy[k] - b.vy[k];
    const float d = std::sqrt(dx * dx + dy * dy) + weight * std::sqrt(dvx * dvx + dvy * dvy);
    if (d > distance) {
      distance = d;
      if (distance > limit) break;
    }
  }
  return distance;
}

double MergingModel::ObservationDistance(const Observation& a, const Observation& b,
                                         double bound) const {
  const bool a_real = a.kind == ObservationKind::kMeasured;
  const bool b_real = b.kind == ObservationKind::kMeasured;
  if (a_real != b_real) {
    // The real observation against a particle propagated in the update: 0 within
    // update_threshold_m, else +inf. Against a search edge: D with a finite search threshold
    // (TAPIR's subtree reuse); never the same with .inf, whose edges hold every outcome.
    const Observation& other = a_real ? b : a;
    if (other.kind != ObservationKind::kUpdate) {
      return search_merges_all_ ? kInf : MeasuredDistance(a, b, bound);
    }
    const double threshold = params_.observation.update_threshold;
    return MeasuredDistance(a, b, threshold) <= threshold ? 0.0 : kInf;
  }
  if (search_merges_all_) return 0.0;  // one edge per action node
  return MeasuredDistance(a, b, bound);
}

double MergingModel::ObservationDistance(const Observation& a, const Observation& b) const {
  return ObservationDistance(a, b, kInf);
}

bool MergingModel::StaysInTargetLane(const Ego& ego, const Action& action) const {
  State next;
  EgoMotion motion;
  StepEgoOf(ego, action, &next, &motion);
  return next.lane0 == target_lane_ &&
         std::abs(next.d0) <= 0.5 * road_->lane(target_lane_).WidthFast(next.p0);
}

bool MergingModel::KeepsStoppable(const Ego& ego, const Action& action) const {
  if (!params_.actions.keep_stoppable) return true;
  const double limit = stop_limit_[static_cast<std::size_t>(ego.lane)];
  if (!std::isfinite(limit)) return true;  // not a lane that ends, or it ends at the map's edge
  // Where the vehicle can be after the step: the model's p_hat advances at the step's initial
  // speed, the vehicle at the mean of both (from a standstill at +1 m/s^2 the model stays put,
  // the vehicle moves 0.5 m), so the bound advances at the larger of the two speeds; a creeping
  // ego otherwise stepped past the stop point, where every action is legal again.
  const double v_next = std::max(0.0, ego.v + action.a * dt_);
  const double extra = std::max(0.0, v_next - ego.v) * dt_;
  // Cheap bound first (far from a lane's end, the usual case): straight ahead at that speed,
  // then a stop at the set's strongest braking.
  const double scale =
      std::max(1.0 - ego.d * road_->lane(ego.lane).CurvatureFast(ego.p), kMinFrenetScale);
  if (ego.p + std::max(ego.v, v_next) / scale * dt_ + ModelStopDistance(v_next, max_braking_) <=
      limit) {
    return true;
  }
  if (CannotStop(ego, max_braking_)) return true;  // doomed already: the set stays whole
  State next;
  EgoMotion motion;
  StepEgoOf(ego, action, &next, &motion);
  if (next.lane0 != ego.lane) return true;  // left the lane that ends
  return !CannotStop(Ego{next.p0 + extra, next.d0, next.v0, action.dtheta, next.lane0},
                     max_braking_);
}

bool MergingModel::IsActionAllowed(const State& state, int action) {
  const Ego ego = StartEgo(state);
  if (first_brake_action_ >= 0 && action >= first_brake_action_) {
    // An emergency action: only where stopping before the end of the ego's lane needs more
    // than a comfortable deceleration (elsewhere the paper's 35 actions, unchanged), or, with
    // keep_stoppable, where none of the paper's actions keeps a stop possible (else no action
    // would be legal, and the search falls back to all of them).
    return CannotStop(ego, params_.actions.brake_from) ||
           !KeepsStoppable(ego, actions_[static_cast<std::size_t>(strongest_set_braking_)]) ||
           (params_.actions.brake_for_leader &&
            LeaderNeedsBraking(ego, state, params_.actions.brake_from));
  }
  const Action& chosen = actions_[static_cast<std::size_t>(action)];
  if (!KeepsStoppable(ego, chosen)) return false;
  if (!params_.actions.keep_target_lane) return true;
  if (ego.lane != target_lane_) return true;
  return StaysInTargetLane(ego, chosen);
}

void MergingModel::ScaleActions(double v) {
  // At and above the reference speed (or without one) the set's own offsets.
  const double v_ref = params_.actions.dtheta_reference_speed;
  const double scale = v < v_ref ? v_ref / std::max(v, kHeuristicMinSpeed) : 1.0;
  sin_dtheta_max_ = 0.0;
  for (std::size_t i = 0; i < actions_.size(); ++i) {
    Action& action = actions_[i];
    action.dtheta = std::clamp(set_dthetas_[i] * scale, -dtheta_limit_, dtheta_limit_);
    action.cos_dtheta = std::cos(action.dtheta);
    action.sin_dtheta = std::sin(action.dtheta);
    sin_dtheta_max_ = std::max(sin_dtheta_max_, std::abs(action.sin_dtheta));
  }
}

}  // namespace merge
