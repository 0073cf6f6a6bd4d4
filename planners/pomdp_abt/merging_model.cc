// The POMDP model (merging_model.h): its construction, the measurement of an observation into the
// model's terms (lane probabilities), the root and the particles sampled from a measurement. The
// step, reward and heuristic are merging_model_step.cc.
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

static_assert(merge::kMaxVehicles == 24,
              "PomdpAbtBeliefSettings::max_vehicles is bounded by kMaxVehicles");

namespace merge {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

FastIdm::FastIdm(const IdmParams& params) : params_(params) {
  const double rounded = std::round(params.delta);
  if (rounded == params.delta && rounded >= 1.0 && rounded <= 8.0) {
    integer_delta_ = static_cast<int>(rounded);
  }
  inverse_two_sqrt_ab_ = 1.0 / (2.0 * std::sqrt(params.a_max * std::abs(params.a_min)));
}

MergingModel::MergingModel(const Road& road, int target_lane, double dt, double ego_length,
                           double ego_width, const VehicleLimits& limits,
                           const PomdpAbtParams& params)
    : road_(&road),
      tables_(road),
      target_lane_(target_lane),
      dt_(dt),
      ego_length_(ego_length),
      ego_width_(ego_width),
      params_(params) {
  std::string error;
  if (!params_.IsValid(&error)) throw std::invalid_argument(error);
  if (target_lane < 0 || target_lane >= road.num_lanes()) {
    throw std::invalid_argument("MergingModel: target lane " + std::to_string(target_lane) +
                                " is not a lane of the road");
  }
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("MergingModel: the planning period must be > 0");
  }
  if (!(ego_length > 0.0 && ego_width > 0.0)) {
    throw std::invalid_argument("MergingModel: the ego's size must be > 0");
  }
  IdmParams idm;
  idm.a_max = params_.idm.a_max;
  idm.a_min = params_.idm.a_min;
  idm.tau = params_.idm.tau;
  idm.delta = params_.idm.delta;
  idm.d_min = params_.idm.d_min;
  idm.v_des = params_.idm.v_des;
  idm.clip_desired_gap = params_.idm.clip_desired_gap;
  idm_ = FastIdm(idm);

  // Actions, clamped to what the vehicle executes.
  dtheta_limit_ = limits.dtheta_max;
  for (double a : params_.actions.accelerations) {
    for (double dtheta : params_.actions.dthetas) {
      Action action;
      action.a = std::clamp(a, limits.a_min, limits.a_max);
      action.dtheta = std::clamp(dtheta, -limits.dtheta_max, limits.dtheta_max);
      action.cos_dtheta = std::cos(action.dtheta);
      action.sin_dtheta = std::sin(action.dtheta);
      sin_dtheta_max_ = std::max(sin_dtheta_max_, std::abs(action.sin_dtheta));
      actions_.push_back(action);
    }
  }
  // The paper's set's strongest braking, straight ahead or nearly (the brake actions' fallback
  // legality below).
  for (int i = 0; i < static_cast<int>(actions_.size()); ++i) {
    const Action& action = actions_[static_cast<std::size_t>(i)];
    const Action& best = actions_[static_cast<std::size_t>(strongest_set_braking_)];
    if (action.a < best.a ||
        (action.a == best.a && std::abs(action.dtheta) < std::abs(best.dtheta))) {
      strongest_set_braking_ = i;
    }
  }
  if (params_.actions.brake < 0.0) {
    first_brake_action_ = static_cast<int>(actions_.size());
    const std::vector<double> straight_ahead = {0.0};
    for (double dtheta : params_.actions.brake_steers ? params_.actions.dthetas : straight_ahead) {
      Action brake;
      brake.a = std::max(params_.actions.brake, limits.a_min);
      brake.dtheta = std::clamp(dtheta, -limits.dtheta_max, limits.dtheta_max);
      brake.cos_dtheta = std::cos(brake.dtheta);
      brake.sin_dtheta = std::sin(brake.dtheta);
      actions_.push_back(brake);
    }
  }
  for (const Action& action : actions_) {
    max_braking_ = std::max(max_braking_, -action.a);
    set_dthetas_.push_back(action.dtheta);
  }
  if (!(sin_dtheta_max_ > 0.0)) {
    throw std::invalid_argument(
        "MergingModel: the action set needs a non-zero heading offset within the vehicle "
        "limits (the heuristic divides by sin(dtheta_max))");
  }
  R_steer_ = params_.reward.SteerWeight();
  search_merges_all_ = std::isinf(params_.observation.threshold);
  ego_box_length_ = ego_length_ + 2.0 * params_.reward.collision_margin;
  ego_box_width_ = ego_width_ + 2.0 * params_.reward.collision_margin;
  sigma_v_des_ = std::sqrt(params_.sigma.v_des_variance);
  sigma_accel_ = std::sqrt(params_.sigma.accel_variance);
  sigma_q_p_ = std::sqrt(params_.q.position_variance);
  sigma_q_v_ = std::sqrt(params_.q.velocity_variance);
  sigma_r_p_ = std::sqrt(params_.r.position_variance);
  sigma_r_v_ = std::sqrt(params_.r.velocity_variance);
  lane_ends_.resize(static_cast<std::size_t>(road.num_lanes()));
  stop_limit_.assign(static_cast<std::size_t>(road.num_lanes()),
                     std::numeric_limits<double>::infinity());
  for (int lane = 0; lane < road.num_lanes(); ++lane) {
    const auto k = static_cast<std::size_t>(lane);
    lane_ends_[k] = road.attributes(lane).ends && lane != target_lane_ ? 1 : 0;
    // Where the ego's centre must stop in a lane that ends: its front before the stop point,
    // with the simulator's lane-end guard's margin (so that a stop the model plans is one the
    // guard accepts).
    if (lane_ends_[k]) {
      stop_limit_[k] = CentreStopLimit(LaneStopStation(road, lane, ego_width_), ego_length_);
    }
  }
  target_neighbours_.assign(static_cast<std::size_t>(road.num_lanes()), 0);
  for (const NeighborInterval& interval : road.neighbors(target_lane_)) {
    target_neighbours_[static_cast<std::size_t>(interval.neighbor)] = 1;
  }
  yield_side_.assign(static_cast<std::size_t>(road.num_lanes()), 0);
  merge_deadline_.assign(static_cast<std::size_t>(road.num_lanes()), 0.0);
  for (int lane = 0; lane < road.num_lanes(); ++lane) {
    const auto k = static_cast<std::size_t>(lane);
    if (!lane_ends_[k]) continue;
    for (const NeighborInterval& interval : road.neighbors(lane)) {
      if (interval.neighbor != target_lane_ || !interval.change_allowed) continue;
      yield_side_[k] = interval.side == Side::kLeft ? 1 : -1;
      merge_deadline_[k] = std::max(merge_deadline_[k], interval.to_p);
    }
  }
}

// ---- Measurement processing -----------------------------------------------------------------

void MergingModel::LaneProbabilities(const Vec2& position, const Vec2& velocity,
                                     const Vec2& heading, MeasuredVehicle* vehicle) const {
  const PomdpAbtLaneProbabilitySettings& settings = params_.lane_probability;
  const int m = road_->num_lanes();
  std::vector<double> log_likelihood(static_cast<std::size_t>(m), -kInf);
  std::vector<LanePoint> points(static_cast<std::size_t>(m));
  double best = -kInf;
  for (int mu = 0; mu < m; ++mu) {
    const Lane& lane = road_->lane(mu);
    const LanePoint point = lane.Project(position);  // e = epsilon_mu(p)
    points[static_cast<std::size_t>(mu)] = point;
    const double half_width = 0.5 * lane.Width(point.p);
    if (!(half_width > 1e-6)) continue;
    const double distance = (position - lane.Position(point.p)).norm();  // D_i(mu)
    const double alpha = heading.dot(lane.Heading(point.p));
    // log f1 + log f2 = -(D / w)^4 + 3 (alpha - 1)
    const double value = -std::pow(distance / half_width, settings.distance_exponent) +
                         settings.heading_gain * (alpha - 1.0);
    log_likelihood[static_cast<std::size_t>(mu)] = value;
    best = std::max(best, value);
  }
  std::vector<int> lanes(static_cast<std::size_t>(m));
  std::iota(lanes.begin(), lanes.end(), 0);
  std::vector<double> probability(static_cast<std::size_t>(m), 0.0);
  if (best == -kInf) {
    // No lane with a width here: the nearest lane, certainly.
    int nearest = 0;
    road_->ProjectToNearestLane(position, &nearest);
    probability[static_cast<std::size_t>(nearest)] = 1.0;
  } else {
    double sum = 0.0;
    for (int mu = 0; mu < m; ++mu) {
      const double w = std::exp(log_likelihood[static_cast<std::size_t>(mu)] - best);
      probability[static_cast<std::size_t>(mu)] = w;
      sum += w;
    }
    for (double& p : probability) p /= sum;  // P(i, mu)
  }
  std::stable_sort(lanes.begin(), lanes.end(), [&](int a, int b) {
    return probability[static_cast<std::size_t>(a)] > probability[static_cast<std::size_t>(b)];
  });
  vehicle->num_hypotheses = 0;
  double kept = 0.0;
  for (int mu : lanes) {
    const double p = probability[static_cast<std::size_t>(mu)];
    if (vehicle->num_hypotheses == kMaxLaneHypotheses) break;
    if (vehicle->num_hypotheses > 0 && p < settings.min_probability) break;
    const Lane& lane = road_->lane(mu);
    const LanePoint& point = points[static_cast<std::size_t>(mu)];
    LaneHypothesis& h = vehicle->hypotheses[static_cast<std::size_t>(vehicle->num_hypotheses++)];
    h.lane = mu;
    h.probability = p;
    h.p = point.p;
    h.v = std::max(0.0, velocity.dot(lane.Heading(point.p)));
    kept += p;
  }
  for (int k = 0; k < vehicle->num_hypotheses; ++k) {
    vehicle->hypotheses[static_cast<std::size_t>(k)].probability /= kept;
  }
}

MergeMeasurement MergingModel::Measure(const merge::Observation& observation) const {
  if (observation.road != nullptr && observation.road != road_) {
    throw std::invalid_argument("MergingModel: the observation's road is not the model's road");
  }
  const EgoState& ego = observation.ego.state;
  if (ego.lane < 0 || ego.lane >= road_->num_lanes()) {
    throw std::invalid_argument("MergingModel: the ego's lane " + std::to_string(ego.lane) +
                                " is not a lane of the road");
  }
  MergeMeasurement measurement;
  measurement.time = observation.time;
  measurement.ego = ego;
  measurement.ego_dtheta = observation.ego.dtheta;

  // The nearest max_vehicles measured vehicles (of the relevant lanes), then in ascending track
  // id order.
  std::vector<std::size_t> selected(observation.others.size());
  std::iota(selected.begin(), selected.end(), std::size_t{0});
  const Vec2 ego_position = observation.ego.position;
  std::stable_sort(selected.begin(), selected.end(), [&](std::size_t a, std::size_t b) {
    return (observation.others[a].position - ego_position).squaredNorm() <
           (observation.others[b].position - ego_position).squaredNorm();
  });
  const std::size_t limit =
      std::min<std::size_t>(static_cast<std::size_t>(params_.belief.max_vehicles), kMaxVehicles);
  // Nearest first; with belief.relevant_lanes_only a vehicle none of whose lane hypotheses is
  // the ego's lane, the target lane or a neighbour of the target lane is passed over (in the
  // model it keeps its lane and follows a leader of its own lane, so it can neither lead nor
  // follow nor meet the ego; a neighbour of the target lane stays in, as a vehicle that may cut
  // in).
  std::vector<MeasuredVehicle> kept;
  kept.reserve(limit);
  for (const std::size_t index : selected) {
    if (kept.size() == limit) break;
    const VehicleMeasurement& m = observation.others[index];
    MeasuredVehicle vehicle;
    vehicle.track_id = m.track_id;
    vehicle.length = m.length;
    vehicle.width = m.width;
    vehicle.position = m.position;
    vehicle.velocity = m.velocity;
    LaneProbabilities(m.position, m.velocity, m.heading, &vehicle);
    if (params_.belief.relevant_lanes_only) {
      bool relevant = false;
      for (int h = 0; h < vehicle.num_hypotheses; ++h) {
        const int lane = vehicle.hypotheses[static_cast<std::size_t>(h)].lane;
        relevant = relevant || lane == ego.lane || lane == target_lane_ ||
                   target_neighbours_[static_cast<std::size_t>(lane)];
      }
      if (!relevant) continue;
    }
    kept.push_back(vehicle);
  }
  std::sort(kept.begin(), kept.end(), [](const MeasuredVehicle& a, const MeasuredVehicle& b) {
    return a.track_id < b.track_id;
  });
  measurement.num_vehicles = static_cast<int>(kept.size());
  for (std::size_t k = 0; k < kept.size(); ++k) measurement.vehicles[k] = kept[k];
  return measurement;
}

void MergingModel::SetVehicles(const MergeMeasurement& measurement) {
  num_vehicles_ = measurement.num_vehicles;
  for (int i = 0; i < num_vehicles_; ++i) {
    const MeasuredVehicle& vehicle = measurement.vehicles[static_cast<std::size_t>(i)];
    const auto k = static_cast<std::size_t>(i);
    track_ids_[k] = vehicle.track_id;
    v_des_[k] = params_.idm.v_des;
    lengths_[k] = vehicle.length;
    widths_[k] = vehicle.width;
    // BoxesOverlap's bounding-circle test: (r_a + r_b)^2 <= (L_a^2 + W_a^2 + L_b^2 + W_b^2) / 2.
    circle_bound_[k] = 0.5 * (ego_box_length_ * ego_box_length_ + ego_box_width_ * ego_box_width_ +
                              vehicle.length * vehicle.length + vehicle.width * vehicle.width);
  }
}

bool MergingModel::SameVehicles(const MergeMeasurement& measurement) const {
  if (measurement.num_vehicles != num_vehicles_) return false;
  for (int i = 0; i < num_vehicles_; ++i) {
    if (measurement.vehicles[static_cast<std::size_t>(i)].track_id !=
        track_ids_[static_cast<std::size_t>(i)]) {
      return false;
    }
  }
  return true;
}

void MergingModel::SetMeasurement(const MergeMeasurement& measurement, int time) {
  measurement_ = measurement;
  measurement_time_ = time;
  const int n = std::min(num_vehicles_, measurement.num_vehicles);
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const MeasuredVehicle& vehicle = measurement.vehicles[k];
    // The speed along the most probable lane (hypotheses are sorted by probability).
    v_des_[k] = params_.idm.v_des_from_speed && vehicle.num_hypotheses > 0
                    ? std::max(params_.idm.v_des_floor, vehicle.hypotheses[0].v)
                    : params_.idm.v_des;
  }
}

void MergingModel::SetRoot(const EgoState& ego, double dtheta, int time) {
  root_ego_ = Ego{ego.p, ego.d, ego.v, dtheta, ego.lane};
  root_time_ = time;
  if (params_.actions.dtheta_reference_speed > 0.0) ScaleActions(ego.v);
}

MergingModel::Observation MergingModel::MakeObservation(const MergeMeasurement& measurement) const {
  Observation z;
  z.kind = ObservationKind::kMeasured;
  const int n = std::min(measurement.num_vehicles, num_vehicles_);
  for (int i = 0; i < n; ++i) {
    const MeasuredVehicle& vehicle = measurement.vehicles[static_cast<std::size_t>(i)];
    const auto k = static_cast<std::size_t>(i);
    z.x[k] = static_cast<float>(vehicle.position.x());
    z.y[k] = static_cast<float>(vehicle.position.y());
    z.vx[k] = static_cast<float>(vehicle.velocity.x());
    z.vy[k] = static_cast<float>(vehicle.velocity.y());
  }
  return z;
}

// ---- Sampling -----------------------------------------------------------------------------------

void MergingModel::SortOrder(State& state) const {
  // Insertion sort by (lane, p): O(n) on the previous step's order.
  const int n = num_vehicles_;
  for (int j = 1; j < n; ++j) {
    const std::uint8_t item = state.order[static_cast<std::size_t>(j)];
    const int lane = state.lane[item];
    const float p = state.p[item];
    int k = j - 1;
    while (k >= 0) {
      const std::uint8_t other = state.order[static_cast<std::size_t>(k)];
      if (state.lane[other] < lane || (state.lane[other] == lane && state.p[other] <= p)) break;
      state.order[static_cast<std::size_t>(k + 1)] = other;
      --k;
    }
    state.order[static_cast<std::size_t>(k + 1)] = item;
  }
}

void MergingModel::SampleFromMeasurement(abt::Rng& rng, State& state) const {
  const MergeMeasurement& m = measurement_;
  state.p0 = m.ego.p;
  state.d0 = m.ego.d;
  state.v0 = m.ego.v;
  state.dtheta = m.ego_dtheta;
  state.lane0 = m.ego.lane;
  state.time = measurement_time_;
  const int n = std::min(num_vehicles_, m.num_vehicles);
  for (int i = 0; i < n; ++i) {
    const MeasuredVehicle& vehicle = m.vehicles[static_cast<std::size_t>(i)];
    // mu ~ P(i, .)
    double u = rng.Uniform01();
    int pick = vehicle.num_hypotheses - 1;
    for (int k = 0; k < vehicle.num_hypotheses; ++k) {
      u -= vehicle.hypotheses[static_cast<std::size_t>(k)].probability;
      if (u < 0.0) {
        pick = k;
        break;
      }
    }
    const LaneHypothesis& h = vehicle.hypotheses[static_cast<std::size_t>(pick)];
    double p = h.p;
    double v = h.v;
    if (sigma_r_p_ > 0.0) p += sigma_r_p_ * rng.Gaussian();
    if (sigma_r_v_ > 0.0) v += sigma_r_v_ * rng.Gaussian();
    const auto k = static_cast<std::size_t>(i);
    state.p[k] = static_cast<float>(p);
    state.v[k] = static_cast<float>(std::max(0.0, v));
    state.lane[k] = static_cast<std::int8_t>(h.lane);
    state.order[k] = static_cast<std::uint8_t>(i);
    state.yield_decel[k] = 0;
    if (params_.yielding.enabled && rng.Uniform01() < params_.yielding.probability) {
      const ClampedNormalDistribution& decel = params_.yielding.decel;
      const double value = std::clamp(decel.mean + decel.sd * rng.Gaussian(), decel.min, decel.max);
      state.yield_decel[k] =
          static_cast<std::uint8_t>(std::clamp(std::lround(value / kYieldDecelUnit), 1L, 255L));
    }
  }
  SortOrder(state);
}

void MergingModel::SampleInitialState(abt::Rng& rng, State& state) {
  SampleFromMeasurement(rng, state);
}

void MergingModel::MakeParticles(int /*action*/, const Observation& /*observation*/,
                                 const abt::ParticleView<State>& /*previous*/, int count,
                                 abt::Rng& rng, abt::ParticleWriter<State>& out) {
  // The measurement behind `observation` was set by SetMeasurement before Solver::Update.
  for (int k = 0; k < count; ++k) SampleFromMeasurement(rng, out.Add());
}

}  // namespace merge
