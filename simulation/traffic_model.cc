#include "simulation/traffic_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "models/vehicle_models.h"

namespace merge {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A manoeuvre is aborted while the centre is in the old lane if a target-lane member is closer.
constexpr double kAbortGap = 1.0;  // [m]
// A recorded vehicle further than this outside every lane is replayed in every mode.
constexpr double kOffLaneMargin = 1.5;  // [m]
// Range in which a driver next to an on-ramp anticipates a merging vehicle ahead.
constexpr double kMergerRange = 150.0;  // [m]
// Speed below which the heading is computed as if the vehicle moved at this speed.
constexpr double kMinHeadingSpeed = 1.0;  // [m/s]
// A lane "ends beside a continuing lane" if its last change-allowed interval reaches to within
// this of its end and the neighbour continues at least kMinContinuation beyond.
constexpr double kEndReach = 30.0;          // [m]
constexpr double kMinContinuation = 50.0;   // [m]
// Lateral state below which a taken-over vehicle keeps its offset instead of steering back.
constexpr double kCentred = 0.05;  // [m], [m/s]
// A recorded vehicle is mid lane change when it moves outwards faster than this beyond a quarter
// of its lane's width.
constexpr double kChangingLateralSpeed = 0.3;  // [m/s]

// Sampling step of the lane-to-lane offset tables of MapNear.
constexpr double kOffsetStep = 10.0;  // [m]

constexpr int kNoVehicle = -2;
constexpr int kEgo = -1;
constexpr int kObstacle = -3;

double Clamp(double value, double lo, double hi) { return std::min(hi, std::max(lo, value)); }

double HeadingAngleFast(const Lane& lane, double p) {
  const Vec2 h = lane.HeadingFast(p);
  return std::atan2(h.y(), h.x());
}

// The minimum-jerk quintic from (e0, e0', e0'' = 0) to (0, 0, 0) over T.
struct Quintic {
  double c0 = 0, c1 = 0, c3 = 0, c4 = 0, c5 = 0;
  static Quintic To0(double e0, double rate0, double T) {
    Quintic q;
    q.c0 = e0;
    q.c1 = rate0;
    q.c3 = (-10.0 * e0 - 6.0 * rate0 * T) / (T * T * T);
    q.c4 = (15.0 * e0 + 8.0 * rate0 * T) / (T * T * T * T);
    q.c5 = (-6.0 * e0 - 3.0 * rate0 * T) / (T * T * T * T * T);
    return q;
  }
  double Value(double t) const { return c0 + t * (c1 + t * t * (c3 + t * (c4 + t * c5))); }
  double Rate(double t) const { return c1 + t * t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5)); }
  double Accel(double t) const { return t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5)); }
};

}  // namespace

// ---- The model ----------------------------------------------------------------------------------

struct TrafficModel::Vehicle {
  int track_id = -1;
  double length = 4.5, width = 2.0;
  bool alive = true;
  bool model = false;        // model-driven (else replayed)
  bool replay_only = false;  // off every lane: replayed in every mode
  bool pending = false;      // reactive entry waiting for room at its entry state
  bool seen = false;         // present in the latest recorded frame
  AgentSample sample;        // replayed: the recorded sample; model: the last emitted one
  AgentSample entry_sample;  // pending: the recorded entry state
  bool has_driver = false;
  TrafficDriver driver;

  // Frenet state in `lane` (the target lane while changing).
  int lane = -1;
  double p = 0.0, d = 0.0, v = 0.0, a = 0.0, d_rate = 0.0, d_accel = 0.0;
  bool maneuver = false;  // lateral profile towards d = 0 in `lane`
  double tau = 0.0, T = 0.0;
  Quintic profile;
  int from_lane = -1;  // lane being left (member of it too) while changing lanes
  double p_from = 0.0, d_from = 0.0;
  double last_change_end = -kInf;
  double next_decision = 0.0;
  bool follows_ego = false;
};

struct TrafficModel::Entry {
  double p = 0.0;
  double v = 0.0;
  double length = 0.0;
  int vehicle = kNoVehicle;
};

struct TrafficModel::Neighbour {
  int vehicle = kNoVehicle;
  double p = 0.0;
  double v = 0.0;
  double length = 0.0;
  bool exists() const { return vehicle != kNoVehicle; }
};

TrafficModel::TrafficModel(const Road& road, double dt, const TrafficSettings& settings,
                           std::uint64_t traffic_seed,
                           const std::unordered_map<int, double>* mean_speeds)
    : road_(road), dt_(dt), settings_(settings), seed_(traffic_seed), mean_speeds_(mean_speeds) {
  std::string error;
  if (!settings_.IsValid(&error)) throw std::invalid_argument(error);
  if (settings_.mode == TrafficMode::kReplay) {
    throw std::invalid_argument("TrafficModel: mode replay needs no model");
  }
  if (!(dt > 0.0)) throw std::invalid_argument("TrafficModel: dt must be > 0");
  generic_idm_ = settings_.Idm(30.0, settings_.time_headway.mean);
  lane_info_.resize(road_.num_lanes());
  lanes_.resize(road_.num_lanes());
  offsets_.resize(static_cast<std::size_t>(road_.num_lanes() * road_.num_lanes()));
  for (int l = 0; l < road_.num_lanes(); ++l) {
    LaneInfo& info = lane_info_[l];
    const Lane& lane = road_.lane(l);
    info.shoulder = road_.attributes(l).is_shoulder;
    if (!road_.attributes(l).ends) continue;
    for (const Side side : {Side::kLeft, Side::kRight}) {
      const NeighborInterval* last = nullptr;
      for (const NeighborInterval& interval : road_.neighbors(l)) {
        if (interval.side == side && interval.change_allowed &&
            (last == nullptr || interval.to_p > last->to_p)) {
          last = &interval;
        }
      }
      if (last == nullptr || last->to_p < lane.length() - kEndReach) continue;
      const LanePoint end = road_.MapToLane(l, lane.length(), 0.0, last->neighbor);
      if (road_.lane(last->neighbor).length() - end.p < kMinContinuation) continue;
      double usable = lane.length();
      while (usable > 0.0 && lane.WidthFast(usable) < settings_.usable_lane_width) {
        usable -= Lane::kTableStep;
      }
      info.dead_end = true;
      info.to_continuation = side;
      info.deadline = std::min(last->to_p, usable);
    }
  }
}

TrafficModel::~TrafficModel() = default;

int TrafficModel::num_model_driven() const {
  int n = 0;
  for (const Vehicle& v : vehicles_) n += (v.alive && v.model) ? 1 : 0;
  return n;
}

const TrafficDriver* TrafficModel::driver(int track_id) const {
  const auto it = index_of_track_.find(track_id);
  if (it == index_of_track_.end() || !vehicles_[it->second].has_driver) return nullptr;
  return &vehicles_[it->second].driver;
}

void TrafficModel::TakeOver(Vehicle* vehicle) {
  const AgentSample& s = vehicle->pending ? vehicle->entry_sample : vehicle->sample;
  EnsureDriver(vehicle);
  int lane = s.lane;
  double p = s.p, d = s.d;
  // The centre may already be past the lane's boundary (the recorded lanelet lags behind).
  for (int hop = 0; hop < 2; ++hop) {
    const double half = 0.5 * road_.lane(lane).WidthFast(p);
    if (std::abs(d) <= half) break;
    const std::optional<int> neighbour =
        road_.NeighborAt(lane, d > 0.0 ? Side::kLeft : Side::kRight, p);
    if (!neighbour) break;
    const LanePoint mapped = MapNear(lane, p, d, *neighbour);
    lane = *neighbour;
    p = mapped.p;
    d = mapped.d;
  }
  const Lane& current = road_.lane(lane);
  const double lane_heading = HeadingAngleFast(current, p);
  const double speed = std::hypot(s.vx, s.vy);
  const double direction = speed > 0.5 ? std::atan2(s.vy, s.vx) : s.heading;
  const double offset = std::remainder(direction - lane_heading, 2.0 * M_PI);
  vehicle->lane = lane;
  vehicle->p = p;
  vehicle->d = d;
  vehicle->v = std::max(0.0, speed * std::cos(offset));
  vehicle->d_rate = speed * std::sin(offset);
  vehicle->d_accel = 0.0;
  vehicle->a = s.lon_accel;
  vehicle->maneuver = false;
  vehicle->from_lane = -1;
  vehicle->model = true;
  vehicle->pending = false;
  vehicle->sample = s;
  // Staggered decisions: a fixed phase per track in [0, decision_period).
  const double phase = std::fmod(0.618034 * static_cast<double>(std::abs(vehicle->track_id)), 1.0);
  vehicle->next_decision = t_ + settings_.decision_period * phase;

  const double w = current.WidthFast(p);
  const Side side = vehicle->d_rate > 0.0 ? Side::kLeft : Side::kRight;
  const double outward = vehicle->d_rate > 0.0 ? d : -d;
  const std::optional<int> neighbour = road_.NeighborAt(lane, side, p);
  const double T_full = vehicle->driver.lane_change_duration;
  if (std::abs(vehicle->d_rate) > kChangingLateralSpeed && outward > 0.25 * w && neighbour &&
      !lane_info_[*neighbour].shoulder) {
    // Mid lane change: continue into the neighbour lane.
    const LanePoint mapped = MapNear(lane, p, d, *neighbour);
    vehicle->from_lane = lane;
    vehicle->p_from = p;
    vehicle->d_from = d;
    vehicle->lane = *neighbour;
    vehicle->p = mapped.p;
    vehicle->d = mapped.d;
    vehicle->T = Clamp(1.8 * std::abs(mapped.d) / std::abs(vehicle->d_rate), 1.0, T_full);
  } else if (std::abs(d) > kCentred || std::abs(vehicle->d_rate) > kCentred) {
    vehicle->T = Clamp(2.0 + std::abs(d), 2.0, T_full);
  } else {
    vehicle->d_rate = 0.0;  // keeps its small offset from the centre (continuous take-over)
    return;
  }
  vehicle->maneuver = true;
  vehicle->tau = 0.0;
  vehicle->profile = Quintic::To0(vehicle->d, vehicle->d_rate, vehicle->T);
}

double TrafficModel::Offset(int lane, double p, int other) const {
  // A lazily filled table of the arc-length offset between the two lanes every kOffsetStep along
  // `lane`, linearly interpolated. An entry is computed by a local projection around its nearest
  // filled neighbour (vehicles move on, so one is usually next to it), else by a full one.
  const int n = road_.num_lanes();
  std::vector<double>& table = offsets_[static_cast<std::size_t>(lane * n + other)];
  const Lane& from = road_.lane(lane);
  const Lane& to = road_.lane(other);
  if (table.empty()) {
    table.assign(static_cast<std::size_t>(from.length() / kOffsetStep) + 2,
                 std::numeric_limits<double>::quiet_NaN());
  }
  const auto entry = [&](std::size_t i) {
    if (!std::isnan(table[i])) return table[i];
    const double at = std::min(static_cast<double>(i) * kOffsetStep, from.length());
    const Vec2 xy = from.PositionFast(at);
    std::optional<double> hint;
    for (std::size_t k = 1; k <= 3 && !hint; ++k) {
      if (i >= k && !std::isnan(table[i - k])) hint = at + table[i - k];
      if (i + k < table.size() && !std::isnan(table[i + k])) hint = at + table[i + k];
    }
    const LanePoint point = hint ? to.ProjectNear(xy, *hint, 4.0 * kOffsetStep) : to.Project(xy);
    table[i] = point.p - at;
    return table[i];
  };
  const double u = Clamp(p, 0.0, from.length()) / kOffsetStep;
  const std::size_t i = std::min(table.size() - 2, static_cast<std::size_t>(u));
  const double f = Clamp(u - static_cast<double>(i), 0.0, 1.0);
  return (1.0 - f) * entry(i) + f * entry(i + 1);
}

LanePoint TrafficModel::MapNear(int lane, double p, double d, int other) const {
  // Road::MapToLane searches the whole target lane; a local search around the offset suffices.
  return road_.lane(other).ProjectNear(road_.lane(lane).ToGlobalFast(p, d),
                                       p + Offset(lane, p, other), 3.0);
}

bool TrafficModel::InOldLane(const Vehicle& vehicle) const {
  if (vehicle.from_lane < 0) return false;
  const Lane& from = road_.lane(vehicle.from_lane);
  if (vehicle.p_from >= from.length()) return false;
  return std::abs(vehicle.d_from) - 0.5 * vehicle.width <
         0.5 * from.WidthFast(vehicle.p_from) - settings_.lane_overlap;
}

bool TrafficModel::Reaches(int lane, double p, double d, double extent, Side side) const {
  const double half = 0.5 * road_.lane(lane).WidthFast(p);
  const double outward = side == Side::kLeft ? d : -d;
  return outward + extent > half + settings_.lane_overlap;
}

void TrafficModel::AddEntry(int lane, double p, double v, double length, int vehicle) {
  if (lane < 0 || lane >= static_cast<int>(lanes_.size())) return;
  lanes_[lane].push_back(Entry{p, v, length, vehicle});
}

void TrafficModel::SortLanes() {
  for (std::vector<Entry>& entries : lanes_) {
    std::sort(entries.begin(), entries.end(), [](const Entry& x, const Entry& y) {
      return x.p != y.p ? x.p < y.p : x.vehicle < y.vehicle;
    });
  }
}

void TrafficModel::BuildMembership(const EgoSample* ego) {
  for (std::vector<Entry>& entries : lanes_) entries.clear();
  ego_lanes_.clear();
  for (int i = 0; i < static_cast<int>(vehicles_.size()); ++i) {
    const Vehicle& vehicle = vehicles_[i];
    if (!vehicle.alive || vehicle.pending) continue;
    if (vehicle.model) {
      AddEntry(vehicle.lane, vehicle.p, vehicle.v, vehicle.length, i);
      if (InOldLane(vehicle)) {
        AddEntry(vehicle.from_lane, vehicle.p_from, vehicle.v, vehicle.length, i);
      }
      continue;
    }
    const AgentSample& s = vehicle.sample;
    if (s.lane < 0) continue;
    const Lane& lane = road_.lane(s.lane);
    const Vec2 h = lane.HeadingFast(s.p);
    const double offset = s.heading - std::atan2(h.y(), h.x());
    const double speed = std::max(0.0, s.vx * h.x() + s.vy * h.y());
    AddEntry(s.lane, s.p, speed, s.length, i);
    const double extent = 0.5 * s.width * std::abs(std::cos(offset)) +
                          0.5 * s.length * std::abs(std::sin(offset));
    for (const Side side : {Side::kLeft, Side::kRight}) {
      if (!Reaches(s.lane, s.p, s.d, extent, side)) continue;
      const std::optional<int> neighbour = road_.NeighborAt(s.lane, side, s.p);
      if (!neighbour) continue;
      const LanePoint mapped = MapNear(s.lane, s.p, s.d, *neighbour);
      AddEntry(*neighbour, mapped.p, speed, s.length, i);
    }
  }
  if (ego != nullptr && ego->lane >= 0) {
    ego_d_ = ego->d;
    ego_dtheta_ = ego->dtheta;
    const double along = ego->v * std::cos(ego->dtheta);
    AddEntry(ego->lane, ego->p, along, ego->length, kEgo);
    ego_lanes_.push_back(ego->lane);
    const double extent = 0.5 * ego->width * std::abs(std::cos(ego->dtheta)) +
                          0.5 * ego->length * std::abs(std::sin(ego->dtheta));
    const double d_ahead = ego->d + ego->v * std::sin(ego->dtheta) * settings_.cut_in_anticipation;
    for (const Side side : {Side::kLeft, Side::kRight}) {
      const double d = side == Side::kLeft ? std::max(ego->d, d_ahead) : std::min(ego->d, d_ahead);
      if (!Reaches(ego->lane, ego->p, d, extent, side)) continue;
      const std::optional<int> neighbour = road_.NeighborAt(ego->lane, side, ego->p);
      if (!neighbour) continue;
      const LanePoint mapped = MapNear(ego->lane, ego->p, ego->d, *neighbour);
      AddEntry(*neighbour, mapped.p, along, ego->length, kEgo);
      ego_lanes_.push_back(*neighbour);
    }
  }
  SortLanes();
}

TrafficModel::Neighbour TrafficModel::Ahead(int lane, double p, int self) const {
  const std::vector<Entry>& entries = lanes_[lane];
  auto it = std::lower_bound(entries.begin(), entries.end(), p,
                             [](const Entry& e, double value) { return e.p < value; });
  for (; it != entries.end(); ++it) {
    if (it->vehicle == self) continue;
    return Neighbour{it->vehicle, it->p, it->v, it->length};
  }
  return Neighbour{};
}

TrafficModel::Neighbour TrafficModel::Behind(int lane, double p, int self) const {
  const std::vector<Entry>& entries = lanes_[lane];
  auto it = std::lower_bound(entries.begin(), entries.end(), p,
                             [](const Entry& e, double value) { return e.p < value; });
  while (it != entries.begin()) {
    --it;
    if (it->vehicle == self) continue;
    return Neighbour{it->vehicle, it->p, it->v, it->length};
  }
  return Neighbour{};
}

double TrafficModel::IdmOf(int vehicle, double v, double v_lead, double gap) const {
  if (vehicle >= 0 && vehicles_[vehicle].model) {
    return IdmAcceleration(v, v_lead, gap, vehicles_[vehicle].driver.idm);
  }
  // A replayed vehicle or the ego as MOBIL's follower: a generic driver that does not brake on a
  // free road at its current speed.
  IdmParams idm = generic_idm_;
  idm.v_des = std::max(v, 1.0);
  return IdmAcceleration(v, v_lead, gap, idm);
}

double TrafficModel::Accelerate(Vehicle* vehicle) {
  const int self = static_cast<int>(vehicle - vehicles_.data());
  const IdmParams& idm = vehicle->driver.idm;
  double acceleration = IdmAcceleration(vehicle->v, vehicle->v, kIdmFreeRoadGap, idm);
  int binding = kNoVehicle;
  const auto follow = [&](int lane, double p) {
    const Neighbour leader = Ahead(lane, p, self);
    if (!leader.exists()) return;
    const double gap = leader.p - p - 0.5 * (leader.length + vehicle->length);
    const double a = IdmAcceleration(vehicle->v, leader.v, gap, idm);
    if (a < acceleration) {
      acceleration = a;
      binding = leader.vehicle;
    }
  };
  follow(vehicle->lane, vehicle->p);
  if (InOldLane(*vehicle)) follow(vehicle->from_lane, vehicle->p_from);
  const LaneInfo& info = lane_info_[vehicle->lane];
  if (vehicle->from_lane < 0 && info.dead_end) {
    const double gap = info.deadline - vehicle->p - 0.5 * vehicle->length;
    const double a = IdmAcceleration(vehicle->v, 0.0, gap, idm);
    if (a < acceleration) {
      acceleration = a;
      binding = kObstacle;
    }
  }
  if (settings_.yielding && vehicle->from_lane < 0 && !info.dead_end) {
    int merger = kNoVehicle;
    const double a = YieldToMerger(*vehicle, self, &merger);
    if (a < acceleration) {
      acceleration = a;
      binding = merger;
    }
  }
  vehicle->a = Clamp(acceleration, -settings_.max_decel, settings_.a_max);
  vehicle->follows_ego = binding == kEgo;
  return acceleration;
}

double TrafficModel::YieldToMerger(const Vehicle& vehicle, int self, int* merger) const {
  double best = kInf;
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const std::optional<int> ramp = road_.NeighborAt(vehicle.lane, side, vehicle.p);
    if (!ramp || !lane_info_[*ramp].dead_end) continue;
    const double here = vehicle.p + Offset(vehicle.lane, vehicle.p, *ramp);
    const Neighbour m = Ahead(*ramp, here, self);
    if (!m.exists() || m.vehicle == kObstacle) continue;
    MergerView view;
    view.gap = m.p - here - 0.5 * (m.length + vehicle.length);
    view.v = m.v;
    view.to_lane_end = lane_info_[*ramp].deadline - (m.p + 0.5 * m.length);
    // The driver's lane lies on the ramp's other side: left of a ramp on its right (d > 0).
    const double toward = side == Side::kRight ? 1.0 : -1.0;
    if (m.vehicle == kEgo) {
      view.toward_offset = toward * ego_d_;
      view.toward_heading = toward * ego_dtheta_;
    } else {
      const Vehicle& other = vehicles_[m.vehicle];
      view.toward_offset = toward * (other.model ? other.d : other.sample.d);
    }
    const double a = YieldAcceleration(vehicle.v, vehicle.driver.idm, vehicle.driver.yield_decel,
                                       view, settings_.yielding_params);
    if (a < best) {
      best = a;
      *merger = m.vehicle;
    }
  }
  return best;
}

void TrafficModel::Decide(Vehicle* vehicle) {
  if (vehicle->from_lane >= 0 || vehicle->maneuver || t_ + 1e-9 < vehicle->next_decision) return;
  vehicle->next_decision += settings_.decision_period;
  if (t_ - vehicle->last_change_end < settings_.min_time_between_changes) return;
  const int self = static_cast<int>(vehicle - vehicles_.data());
  const int lane = vehicle->lane;
  const LaneInfo& info = lane_info_[lane];
  const double p = vehicle->p, v = vehicle->v, L = vehicle->length;
  const double T = vehicle->driver.lane_change_duration;
  const IdmParams& idm = vehicle->driver.idm;

  // The driver's acceleration now, counting a merging vehicle on an adjacent on-ramp ahead as a
  // leader it will soon have (the incentive to make room).
  double self_now = vehicle->a;
  if (settings_.anticipate_mergers && !info.dead_end) {
    for (const Side side : {Side::kLeft, Side::kRight}) {
      const std::optional<int> ramp = road_.NeighborAt(lane, side, p);
      if (!ramp || !lane_info_[*ramp].dead_end) continue;
      const double here = p + Offset(lane, p, *ramp);
      const Neighbour merger = Ahead(*ramp, here, self);
      if (!merger.exists()) continue;
      const double gap = merger.p - here - 0.5 * (merger.length + L);
      if (gap > 0.0 && gap < kMergerRange) {
        self_now = std::min(self_now, IdmAcceleration(v, merger.v, gap, idm));
      }
    }
  }

  const Neighbour old_leader = Ahead(lane, p, self);
  const Neighbour old_follower = Behind(lane, p, self);
  double best_incentive = -kInf;
  int best_target = -1;
  LanePoint best_point;
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const bool mandatory = info.dead_end && side == info.to_continuation;
    if (info.dead_end && !mandatory) continue;
    const std::optional<int> target = road_.ChangeTargetAt(lane, side, p);
    if (!target || lane_info_[*target].shoulder || lane_info_[*target].dead_end) continue;
    // The position in the target lane by the lanes' offset (exact projection for the chosen one).
    LanePoint point;
    point.p = p + Offset(lane, p, *target);
    const double target_length = road_.lane(*target).length();
    if (point.p <= 0.0 || point.p >= target_length) continue;
    if (!mandatory) {
      // Discretionary: the change must stay allowed through the crossing, and the target lane
      // must continue beyond the manoeuvre.
      if (road_.ChangeTargetAt(lane, side, p + 0.5 * v * T) != target) continue;
      if (target_length - point.p < v * T + 20.0) continue;
    }
    const Neighbour leader = Ahead(*target, point.p, self);
    const Neighbour follower = Behind(*target, point.p, self);
    const double gap_front =
        leader.exists() ? leader.p - point.p - 0.5 * (leader.length + L) : kInf;
    const double gap_rear =
        follower.exists() ? point.p - follower.p - 0.5 * (follower.length + L) : kInf;
    if (gap_front < settings_.min_change_gap || gap_rear < settings_.min_change_gap) continue;

    MobilAccelerations acc;
    acc.self_now = self_now;
    acc.self_after = leader.exists() ? IdmAcceleration(v, leader.v, gap_front, idm)
                                     : IdmAcceleration(v, v, kIdmFreeRoadGap, idm);
    if (follower.exists()) {
      const double vf = follower.v;
      acc.new_follower_now =
          leader.exists()
              ? IdmOf(follower.vehicle, vf, leader.v,
                      leader.p - follower.p - 0.5 * (leader.length + follower.length))
              : IdmOf(follower.vehicle, vf, vf, kIdmFreeRoadGap);
      acc.new_follower_after = IdmOf(follower.vehicle, vf, v, gap_rear);
    }
    if (old_follower.exists()) {
      const double vo = old_follower.v;
      const double gap_o = p - old_follower.p - 0.5 * (old_follower.length + L);
      acc.old_follower_now = IdmOf(old_follower.vehicle, vo, v, gap_o);
      acc.old_follower_after =
          old_leader.exists()
              ? IdmOf(old_follower.vehicle, vo, old_leader.v,
                      old_leader.p - old_follower.p -
                          0.5 * (old_leader.length + old_follower.length))
              : IdmOf(old_follower.vehicle, vo, vo, kIdmFreeRoadGap);
    }
    MobilParams mobil = vehicle->driver.mobil;
    if (mandatory) {
      mobil.preferred_side = side;
      mobil.bias = settings_.mandatory_bias;
    }
    const MobilDecision decision = EvaluateMobil(acc, side, mobil);
    if (!decision.change || acc.self_after < -settings_.b_safe) continue;
    if (decision.incentive > best_incentive) {
      best_incentive = decision.incentive;
      best_target = *target;
      best_point = point;
    }
  }
  if (best_target < 0) return;
  best_point = MapNear(lane, p, vehicle->d, best_target);

  vehicle->from_lane = lane;
  vehicle->p_from = p;
  vehicle->d_from = vehicle->d;
  vehicle->lane = best_target;
  vehicle->p = best_point.p;
  vehicle->d = best_point.d;
  vehicle->maneuver = true;
  vehicle->tau = 0.0;
  vehicle->T = T;
  vehicle->profile = Quintic::To0(vehicle->d, vehicle->d_rate, T);
  ++lane_changes_started_;
  // Visible to the decisions that follow in this step.
  std::vector<Entry>& entries = lanes_[best_target];
  const Entry entry{vehicle->p, v, L, self};
  entries.insert(std::upper_bound(entries.begin(), entries.end(), entry,
                                  [](const Entry& x, const Entry& y) {
                                    return x.p != y.p ? x.p < y.p : x.vehicle < y.vehicle;
                                  }),
                 entry);
}

void TrafficModel::CheckAbort(Vehicle* vehicle) {
  if (vehicle->from_lane < 0) return;
  const double half = 0.5 * road_.lane(vehicle->lane).WidthFast(vehicle->p);
  if (std::abs(vehicle->d) <= half) return;  // the centre has crossed: no way back
  const int self = static_cast<int>(vehicle - vehicles_.data());
  const Neighbour leader = Ahead(vehicle->lane, vehicle->p, self);
  const Neighbour follower = Behind(vehicle->lane, vehicle->p, self);
  const double L = vehicle->length;
  const double gap_front =
      leader.exists() ? leader.p - vehicle->p - 0.5 * (leader.length + L) : kInf;
  const double gap_rear =
      follower.exists() ? vehicle->p - follower.p - 0.5 * (follower.length + L) : kInf;
  if (gap_front >= kAbortGap && gap_rear >= kAbortGap) return;
  // Back to the old lane's centre: a change from the target lane back to the old one.
  const LanePoint back = MapNear(vehicle->lane, vehicle->p, vehicle->d, vehicle->from_lane);
  const int target = vehicle->lane;
  vehicle->lane = vehicle->from_lane;
  vehicle->from_lane = target;
  vehicle->p_from = vehicle->p;
  vehicle->d_from = vehicle->d;
  vehicle->p = back.p;
  vehicle->d = back.d;
  vehicle->T = std::max(1.5, vehicle->tau);
  vehicle->tau = 0.0;
  vehicle->profile = Quintic::To0(vehicle->d, vehicle->d_rate, vehicle->T);
  vehicle->maneuver = true;
  ++lane_changes_aborted_;
}

void TrafficModel::Integrate(Vehicle* vehicle) {
  const Lane& lane = road_.lane(vehicle->lane);
  const double a = vehicle->a;
  double ds = 0.0;
  double v_next = 0.0;
  if (a < 0.0 && vehicle->v + a * dt_ < 0.0) {
    ds = 0.5 * vehicle->v * vehicle->v / -a;  // stops within the step (StepNonEgo)
  } else {
    ds = vehicle->v * dt_ + 0.5 * a * dt_ * dt_;
    v_next = vehicle->v + a * dt_;
  }
  const double scale = std::max(kMinFrenetScale, 1.0 - vehicle->d * lane.CurvatureFast(vehicle->p));
  vehicle->p += ds / scale;
  vehicle->v = std::max(0.0, v_next);
  if (vehicle->maneuver) {
    vehicle->tau += dt_;
    if (vehicle->tau >= vehicle->T) {
      vehicle->maneuver = false;
      vehicle->d = 0.0;
      vehicle->d_rate = 0.0;
      vehicle->d_accel = 0.0;
      if (vehicle->from_lane >= 0) {
        vehicle->from_lane = -1;
        vehicle->last_change_end = t_ + dt_;
      }
    } else {
      vehicle->d = vehicle->profile.Value(vehicle->tau);
      vehicle->d_rate = vehicle->profile.Rate(vehicle->tau);
      vehicle->d_accel = vehicle->profile.Accel(vehicle->tau);
    }
  }
  if (vehicle->from_lane >= 0) {
    const Lane& from = road_.lane(vehicle->from_lane);
    const LanePoint point =
        from.ProjectNear(lane.ToGlobalFast(vehicle->p, vehicle->d), vehicle->p_from + ds, 10.0);
    vehicle->p_from = point.p;
    vehicle->d_from = point.d;
  }
  if (vehicle->p >= lane.length()) vehicle->alive = false;  // leaves the map
}

void TrafficModel::EnsureDriver(Vehicle* vehicle) {
  if (vehicle->has_driver) return;
  const AgentSample& s = vehicle->pending ? vehicle->entry_sample : vehicle->sample;
  double mean = std::hypot(s.vx, s.vy);
  if (mean_speeds_ != nullptr) {
    const auto it = mean_speeds_->find(vehicle->track_id);
    if (it != mean_speeds_->end()) mean = it->second;
  }
  vehicle->driver = DrawTrafficDriver(settings_, mean, seed_, vehicle->track_id);
  vehicle->has_driver = true;
}

void TrafficModel::HybridTriggers(const EgoSample* ego) {
  bool any = false;
  for (int i = 0; i < static_cast<int>(vehicles_.size()); ++i) {
    Vehicle& vehicle = vehicles_[i];
    if (!vehicle.alive || vehicle.model || vehicle.replay_only || vehicle.pending) continue;
    const AgentSample& s = vehicle.sample;
    bool trigger = false;
    if (ego != nullptr && ego->lane >= 0 &&
        std::hypot(ego->x - s.x, ego->y - s.y) < settings_.interaction_distance) {
      const std::optional<int> left = road_.NeighborAt(s.lane, Side::kLeft, s.p);
      const std::optional<int> right = road_.NeighborAt(s.lane, Side::kRight, s.p);
      for (const int lane : ego_lanes_) {
        trigger = trigger || lane == s.lane || (left && lane == *left) || (right && lane == *right);
      }
    }
    // A leader in its own lane that does not follow the recording (the ego, or a model-driven
    // vehicle away from its recorded position) switches the vehicle within the interaction
    // distance, or within IDM's desired gap if that is longer: a switch closer than the desired
    // gap would begin with an emergency braking that no driver who saw the leader would need.
    const Neighbour leader = Ahead(s.lane, s.p, i);
    const bool unrecorded_leader =
        leader.vehicle == kEgo || (leader.vehicle >= 0 && vehicles_[leader.vehicle].model);
    if (!trigger && unrecorded_leader) {
      EnsureDriver(&vehicle);
      const double v = std::hypot(s.vx, s.vy);
      const double reach = std::max(settings_.interaction_distance,
                                    IdmDesiredGap(v, leader.v, vehicle.driver.idm));
      const double gap = leader.p - s.p - 0.5 * (leader.length + s.length);
      if (gap < reach) {
        if (leader.vehicle == kEgo) {
          trigger = true;
        } else {
          const Vehicle& lead = vehicles_[leader.vehicle];
          const auto recorded = recorded_now_.find(lead.track_id);
          const double deviation =
              recorded == recorded_now_.end()
                  ? kInf
                  : std::hypot(lead.sample.x - recorded->second.x,
                               lead.sample.y - recorded->second.y);
          trigger = deviation > settings_.cascade_deviation;
        }
      }
    }
    if (trigger) {
      TakeOver(&vehicle);
      any = true;
    }
  }
  if (any) BuildMembership(ego);
}

void TrafficModel::Admit(const std::vector<AgentSample>& recorded) {
  recorded_now_.clear();
  for (Vehicle& vehicle : vehicles_) vehicle.seen = false;
  const bool keep_recorded = settings_.mode == TrafficMode::kHybrid;  // for the cascade
  for (const AgentSample& s : recorded) {
    if (keep_recorded) recorded_now_[s.track_id] = s;
    auto it = index_of_track_.find(s.track_id);
    if (it == index_of_track_.end()) {
      Vehicle vehicle;
      vehicle.track_id = s.track_id;
      vehicle.length = s.length;
      vehicle.width = s.width;
      vehicle.sample = s;
      vehicle.entry_sample = s;
      const bool on_lane =
          s.lane >= 0 && std::abs(s.d) <= 0.5 * road_.lane(s.lane).WidthFast(s.p) + kOffLaneMargin;
      vehicle.replay_only = !on_lane;
      // Reactive: every vehicle enters by the model once there is room. Hybrid: a vehicle
      // enters replayed, unless model-driven vehicles (a queue that backed up further than
      // recorded) leave it no room at its entry; then it waits and enters by the model.
      vehicle.pending = on_lane && (settings_.mode == TrafficMode::kReactive ||
                                    !RoomAtEntry(vehicle, /*model_only=*/true));
      index_of_track_[s.track_id] = static_cast<int>(vehicles_.size());
      vehicles_.push_back(vehicle);
      it = index_of_track_.find(s.track_id);
    }
    Vehicle& vehicle = vehicles_[it->second];
    vehicle.seen = true;
    if (vehicle.alive && !vehicle.model && !vehicle.pending) vehicle.sample = s;
  }
  for (Vehicle& vehicle : vehicles_) {
    if (vehicle.alive && !vehicle.model && !vehicle.pending && !vehicle.seen) {
      vehicle.alive = false;  // the recorded track ended
    }
  }
  // Entries waiting for room: at the recorded entry state once there is room in the lane.
  for (Vehicle& vehicle : vehicles_) {
    if (!vehicle.alive || !vehicle.pending) continue;
    if (RoomAtEntry(vehicle, settings_.mode == TrafficMode::kHybrid)) TakeOver(&vehicle);
  }
}

bool TrafficModel::RoomAtEntry(const Vehicle& vehicle, bool model_only) const {
  const AgentSample& s = vehicle.entry_sample;
  for (const Vehicle& other : vehicles_) {
    if (&other == &vehicle || !other.alive || other.pending) continue;
    if (model_only && !other.model) continue;
    int lane = -1;
    double p = 0.0;
    if (other.model) {
      lane = other.lane;
      p = other.p;
    } else {
      lane = other.sample.lane;
      p = other.sample.p;
    }
    const bool in_lane = lane == s.lane || (other.model && other.from_lane == s.lane);
    if (!in_lane) continue;
    if (other.model && other.from_lane == s.lane && lane != s.lane) p = other.p_from;
    const double gap = std::abs(p - s.p) - 0.5 * (other.length + s.length);
    // Ahead, the entry speed must also be shed within the gap at the comfortable deceleration:
    // a car entering at 8 m/s 2 m behind the end of a queue would run into it.
    double needed = settings_.d_min;
    if (p > s.p) {
      const double closing = std::hypot(s.vx, s.vy) -
                             (other.model ? other.v : std::hypot(other.sample.vx, other.sample.vy));
      if (closing > 0.0) needed += closing * closing / (2.0 * settings_.comfortable_decel);
    }
    if (gap < needed) return false;
  }
  return true;
}

AgentSample TrafficModel::SampleOf(const Vehicle& vehicle) const {
  const Lane& lane = road_.lane(vehicle.lane);
  const Vec2 xy = lane.ToGlobalFast(vehicle.p, vehicle.d);
  const Vec2 h = lane.HeadingFast(vehicle.p);
  const Vec2 n(-h.y(), h.x());
  const double heading = std::atan2(h.y(), h.x()) +
                         std::atan2(vehicle.d_rate, std::max(vehicle.v, kMinHeadingSpeed));
  AgentSample s;
  s.track_id = vehicle.track_id;
  s.x = xy.x();
  s.y = xy.y();
  s.heading = heading;
  const Vec2 velocity = vehicle.v * h + vehicle.d_rate * n;
  const Vec2 acceleration = vehicle.a * h + vehicle.d_accel * n;
  s.vx = velocity.x();
  s.vy = velocity.y();
  s.ax = acceleration.x();
  s.ay = acceleration.y();
  s.length = vehicle.length;
  s.width = vehicle.width;
  const bool in_old_lane =
      vehicle.from_lane >= 0 && std::abs(vehicle.d) > 0.5 * lane.WidthFast(vehicle.p);
  s.lane = in_old_lane ? vehicle.from_lane : vehicle.lane;
  s.p = in_old_lane ? vehicle.p_from : vehicle.p;
  s.d = in_old_lane ? vehicle.d_from : vehicle.d;
  s.reactive = true;
  s.lon_accel = vehicle.a;
  s.follows_ego = vehicle.follows_ego;
  return s;
}

void TrafficModel::Emit(std::vector<AgentSample>* out) {
  out->clear();
  for (Vehicle& vehicle : vehicles_) {
    if (!vehicle.alive || vehicle.pending) continue;
    if (vehicle.model) vehicle.sample = SampleOf(vehicle);
    out->push_back(vehicle.sample);
  }
  std::sort(out->begin(), out->end(),
            [](const AgentSample& x, const AgentSample& y) { return x.track_id < y.track_id; });
}

void TrafficModel::Start(const std::vector<AgentSample>& recorded, const EgoSample* ego,
                         std::vector<AgentSample>* out) {
  vehicles_.clear();
  index_of_track_.clear();
  t_ = 0.0;
  lane_changes_started_ = 0;
  lane_changes_aborted_ = 0;
  Admit(recorded);
  // Taken over at their recorded state (not "entering": every vehicle present at the first frame
  // starts, room or not).
  for (Vehicle& vehicle : vehicles_) {
    if (vehicle.pending) TakeOver(&vehicle);
  }
  BuildMembership(ego);
  if (settings_.mode == TrafficMode::kHybrid) HybridTriggers(ego);
  for (Vehicle& vehicle : vehicles_) {
    if (vehicle.alive && vehicle.model) Accelerate(&vehicle);
  }
  Emit(out);
}

void TrafficModel::Step(const std::vector<AgentSample>& recorded_next, const EgoSample* ego,
                        std::vector<AgentSample>* out) {
  BuildMembership(ego);
  if (settings_.mode == TrafficMode::kHybrid) HybridTriggers(ego);
  for (Vehicle& vehicle : vehicles_) {
    if (vehicle.alive && vehicle.model) Accelerate(&vehicle);
  }
  for (Vehicle& vehicle : vehicles_) {
    if (!vehicle.alive || !vehicle.model) continue;
    CheckAbort(&vehicle);
    Decide(&vehicle);
  }
  for (Vehicle& vehicle : vehicles_) {
    if (vehicle.alive && vehicle.model) Integrate(&vehicle);
  }
  t_ += dt_;
  Admit(recorded_next);
  Emit(out);
}

}  // namespace merge
