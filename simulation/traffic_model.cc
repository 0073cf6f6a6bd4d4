#include "simulation/traffic_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "models/vehicle_models.h"
#include "simulation/traffic_lanes.h"
#include "simulation/traffic_model_parts.h"

namespace merge {

using namespace traffic_internal;  // NOLINT(build/namespaces): the model's own constants

// ---- The model ----------------------------------------------------------------------------------

TrafficModel::TrafficModel(const Road& road, double dt, const TrafficSettings& settings,
                           std::uint64_t traffic_seed,
                           const std::unordered_map<int, double>* mean_speeds,
                           const DriverCalibration* calibration, int start_frame)
    : road_(road),
      dt_(dt),
      settings_(settings),
      seed_(traffic_seed),
      mean_speeds_(mean_speeds),
      calibration_(settings.drivers != TrafficDrivers::kDrawn ? calibration : nullptr),
      start_frame_(start_frame) {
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
  const std::vector<LaneEnd> ends = FindLaneEnds(road_, settings_.usable_lane_width);
  for (int l = 0; l < road_.num_lanes(); ++l) {
    LaneInfo& info = lane_info_[l];
    info.shoulder = road_.attributes(l).is_shoulder;
    info.dead_end = ends[l].dead_end;
    info.to_continuation = ends[l].to_continuation;
    info.deadline = ends[l].deadline;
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
    // Not beside the neighbour's part of the road (a projection clamped to its ends).
    if (!(mapped.p > 0.0 && mapped.p < road_.lane(*neighbour).length())) break;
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
  vehicle->perceived_count = 0;
  // The plan's changes that the record has already crossed are behind the driver (one under way
  // is continued below, as any lane change caught in the middle).
  vehicle->next_plan = 0;
  if (vehicle->driver.plan != nullptr) {
    const int frame = CurrentFrame();
    const std::vector<RecordedLaneChange>& plan = *vehicle->driver.plan;
    while (vehicle->next_plan < plan.size() && plan[vehicle->next_plan].cross_frame <= frame) {
      ++vehicle->next_plan;
    }
  }
  // Staggered decisions: a fixed phase per track in [0, decision_period).
  const double phase = std::fmod(0.618034 * static_cast<double>(std::abs(vehicle->track_id)), 1.0);
  vehicle->next_decision = t_ + settings_.decision_period * phase;

  const double w = current.WidthFast(p);
  const Side side = vehicle->d_rate > 0.0 ? Side::kLeft : Side::kRight;
  const double outward = vehicle->d_rate > 0.0 ? d : -d;
  std::optional<int> neighbour = road_.NeighborAt(lane, side, p);
  const double T_full = vehicle->driver.lane_change_duration;
  // A calibrated driver whose record is in the middle of a planned change (begun, not yet
  // crossed) continues it however little it has moved sideways yet: steering back to its lane
  // centre first would cross seconds after its record did.
  double T_planned = 0.0;
  if (vehicle->driver.plan != nullptr && vehicle->next_plan < vehicle->driver.plan->size()) {
    const RecordedLaneChange& change = (*vehicle->driver.plan)[vehicle->next_plan];
    const int frame = CurrentFrame();
    for (const Side toward : {Side::kLeft, Side::kRight}) {
      if (change.start_frame <= frame && change.from_lane == lane &&
          road_.NeighborAt(lane, toward, p) == change.to_lane) {
        neighbour = change.to_lane;
        T_planned = Clamp((change.cross_frame - frame) * dt_ + 0.5 * change.duration, 1.0,
                          std::max(1.0, change.duration));
        ++vehicle->next_plan;
        break;
      }
    }
  }
  bool steer = true;
  if (T_planned > 0.0 || (std::abs(vehicle->d_rate) > kChangingLateralSpeed && outward > 0.25 * w &&
                          neighbour && !lane_info_[*neighbour].shoulder)) {
    // Mid lane change: continue into the neighbour lane.
    const LanePoint mapped = MapNear(lane, p, d, *neighbour);
    vehicle->from_lane = lane;
    vehicle->p_from = p;
    vehicle->d_from = d;
    vehicle->lane = *neighbour;
    vehicle->p = mapped.p;
    vehicle->d = mapped.d;
    vehicle->T = T_planned > 0.0
                     ? T_planned
                     : Clamp(1.8 * std::abs(mapped.d) / std::abs(vehicle->d_rate), 1.0, T_full);
  } else if (std::abs(d) > kCentred || std::abs(vehicle->d_rate) > kCentred) {
    vehicle->T = Clamp(2.0 + std::abs(d), 2.0, T_full);
  } else {
    vehicle->d_rate = 0.0;  // keeps its small offset from the centre (continuous take-over)
    steer = false;
  }
  if (steer) {
    vehicle->maneuver = true;
    vehicle->tau = 0.0;
    vehicle->profile = Quintic::To0(vehicle->d, vehicle->d_rate, vehicle->T);
  }
  // The recorded heading, so that the vehicle is where and how it was at the take-over (the
  // overlap guard's step of length 0); its motion turns it from the next step on.
  vehicle->heading_offset = std::remainder(
      s.heading - HeadingAngleFast(road_.lane(vehicle->lane), vehicle->p), 2.0 * M_PI);
}

void TrafficModel::EnsureDriver(Vehicle* vehicle) {
  if (vehicle->has_driver) return;
  const AgentSample& s = vehicle->pending ? vehicle->entry_sample : vehicle->sample;
  double mean = std::hypot(s.vx, s.vy);
  if (mean_speeds_ != nullptr) {
    const auto it = mean_speeds_->find(vehicle->track_id);
    if (it != mean_speeds_->end()) mean = it->second;
  }
  const CalibratedDriver* fit =
      calibration_ != nullptr ? calibration_->Find(vehicle->track_id) : nullptr;
  if (fit != nullptr && fit->fitted()) {
    vehicle->driver = CalibratedTrafficDriver(settings_, *fit, mean, seed_, vehicle->track_id,
                                              settings_.drivers == TrafficDrivers::kCalibrated);
  } else {
    vehicle->driver = DrawTrafficDriver(settings_, mean, seed_, vehicle->track_id);
    drawn_drivers_ += settings_.drivers != TrafficDrivers::kDrawn ? 1 : 0;
  }
  vehicle->has_driver = true;
}

int TrafficModel::CurrentFrame() const {
  return start_frame_ + static_cast<int>(std::lround(t_ / dt_));
}

bool TrafficModel::EgoOffRecord(const EgoSample* ego, const AgentSample* recorded_ego) const {
  if (ego == nullptr || ego->lane < 0) return false;
  if (recorded_ego == nullptr) return true;
  return std::hypot(ego->x - recorded_ego->x, ego->y - recorded_ego->y) >
         settings_.cascade_deviation;
}

bool TrafficModel::NearItsLane(const AgentSample& s) const {
  return s.lane >= 0 && std::abs(s.d) <= 0.5 * road_.lane(s.lane).WidthFast(s.p) + kOffLaneMargin;
}

bool TrafficModel::OnItsLane(const AgentSample& s) const {
  // A located (p, d) that is not where the vehicle is -- a projection clamped to an end of the
  // lane, or one that jumped to another part of it -- is no state to take over.
  if (!NearItsLane(s)) return false;
  const Vec2 located = road_.lane(s.lane).ToGlobalFast(s.p, s.d);
  return std::hypot(located.x() - s.x, located.y() - s.y) <= kLocatedTolerance;
}

void TrafficModel::HybridTriggers(const EgoSample* ego, const AgentSample* recorded_ego) {
  // An ego on its record is the recorded vehicle: the traffic around it drives as recorded.
  const bool ego_off_record = EgoOffRecord(ego, recorded_ego);
  bool any = false;
  for (int i = 0; i < static_cast<int>(vehicles_.size()); ++i) {
    Vehicle& vehicle = vehicles_[i];
    if (!vehicle.alive || vehicle.model || vehicle.replay_only || vehicle.pending) continue;
    const AgentSample& s = vehicle.sample;
    bool trigger = false;
    if (ego_off_record && std::hypot(ego->x - s.x, ego->y - s.y) < settings_.interaction_distance) {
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
    const bool unrecorded_leader = (leader.vehicle == kEgo && ego_off_record) ||
                                   (leader.vehicle >= 0 && vehicles_[leader.vehicle].model);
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
    if (trigger && !OnItsLane(s)) {
      vehicle.replay_only = true;  // past its lane's end or off it: the model cannot drive it
    } else if (trigger) {
      TakeOver(&vehicle);
      any = true;
    }
  }
  if (any) BuildMembership(ego);
}

void TrafficModel::Admit(const std::vector<AgentSample>& recorded) {
  recorded_now_.clear();
  for (Vehicle& vehicle : vehicles_) vehicle.seen = false;
  // Hybrid's cascade and record tracking compare with the recorded samples of the frame.
  const bool keep_recorded =
      settings_.mode == TrafficMode::kHybrid || settings_.record_tracking > 0.0;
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
      // An entry's projection may be clamped to its lane's start (it enters the map there).
      const bool on_lane = NearItsLane(s);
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
  const double heading = std::atan2(h.y(), h.x()) + vehicle.heading_offset;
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

void TrafficModel::Emit(std::vector<AgentSample>* out, bool samples_current) {
  out->clear();
  for (Vehicle& vehicle : vehicles_) {
    if (!vehicle.alive || vehicle.pending) continue;
    if (vehicle.model && !samples_current) vehicle.sample = SampleOf(vehicle);
    out->push_back(vehicle.sample);
  }
  std::sort(out->begin(), out->end(),
            [](const AgentSample& x, const AgentSample& y) { return x.track_id < y.track_id; });
}

void TrafficModel::Start(const std::vector<AgentSample>& recorded, const EgoSample* ego,
                         std::vector<AgentSample>* out, const AgentSample* recorded_ego) {
  vehicles_.clear();
  index_of_track_.clear();
  t_ = 0.0;
  lane_changes_started_ = 0;
  lane_changes_aborted_ = 0;
  guard_interventions_ = 0;
  guard_takeovers_ = 0;
  guard_held_entries_ = 0;
  unresolved_overlaps_ = 0;
  drawn_drivers_ = 0;
  planned_changes_ = 0;
  abandoned_plans_ = 0;
  ego_off_record_ = EgoOffRecord(ego, recorded_ego);
  Admit(recorded);
  // Taken over at their recorded state (not "entering": every vehicle present at the first frame
  // starts, room or not).
  for (Vehicle& vehicle : vehicles_) {
    if (vehicle.pending) TakeOver(&vehicle);
  }
  BuildMembership(ego);
  if (settings_.mode == TrafficMode::kHybrid) HybridTriggers(ego, recorded_ego);
  for (Vehicle& vehicle : vehicles_) {
    if (vehicle.alive && vehicle.model) Accelerate(&vehicle);
    // The first Step perceives this frame again: the reaction delay counts from there.
    vehicle.perceived_count = 0;
  }
  Emit(out);
}

void TrafficModel::Step(const std::vector<AgentSample>& recorded_next, const EgoSample* ego,
                        std::vector<AgentSample>* out, const AgentSample* recorded_ego) {
  ego_off_record_ = EgoOffRecord(ego, recorded_ego);
  BuildMembership(ego);
  if (settings_.mode == TrafficMode::kHybrid) HybridTriggers(ego, recorded_ego);
  for (Vehicle& vehicle : vehicles_) {
    if (vehicle.alive && vehicle.model) Accelerate(&vehicle);
  }
  for (Vehicle& vehicle : vehicles_) {
    if (!vehicle.alive || !vehicle.model) continue;
    CheckAbort(&vehicle);
    Decide(&vehicle);
  }
  before_motion_ = vehicles_;
  for (Vehicle& vehicle : vehicles_) {
    if (vehicle.alive && vehicle.model) Integrate(&vehicle);
  }
  t_ += dt_;
  Admit(recorded_next);
  unresolved_overlaps_ += SeparateOverlaps(&before_motion_);
  Emit(out, /*samples_current=*/true);
}

}  // namespace merge
