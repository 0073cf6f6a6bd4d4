// The reactive traffic model (traffic_model.h) in motion: lane membership and the offsets between
// lanes, leaders and followers, IDM with yielding, MOBIL decisions and aborts, kinematics.
#include "simulation/traffic_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "models/vehicle_models.h"
#include "simulation/traffic_model_parts.h"

namespace merge {

using namespace traffic_internal;  // NOLINT(build/namespaces): the model's own constants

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
      // Not changing lanes but still reaching into a neighbour lane (taken over off its lane
      // centre, steering back): a member of it, as a recorded vehicle there is (and as the
      // driver calibration counts it).
      vehicles_[i].reach_lane = -1;
      if (vehicle.from_lane < 0) {
        for (const Side side : {Side::kLeft, Side::kRight}) {
          if (!Reaches(vehicle.lane, vehicle.p, vehicle.d, 0.5 * vehicle.width, side)) continue;
          const std::optional<int> neighbour = road_.NeighborAt(vehicle.lane, side, vehicle.p);
          if (!neighbour) continue;
          const LanePoint mapped = MapNear(vehicle.lane, vehicle.p, vehicle.d, *neighbour);
          AddEntry(*neighbour, mapped.p, vehicle.v, vehicle.length, i);
          vehicles_[i].reach_lane = *neighbour;
          vehicles_[i].p_reach = mapped.p;
        }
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
    const double extent =
        0.5 * s.width * std::abs(std::cos(offset)) + 0.5 * s.length * std::abs(std::sin(offset));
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
  // Record tracking's bound: IDM behind the same leaders without a desired speed.
  IdmParams unbounded = idm;
  unbounded.v_des = 1e3;
  unbounded.a_max = std::max(idm.a_max, kTrackingBoundAccel);
  double tracking_bound = unbounded.a_max;
  const auto follow = [&](int lane, double p) {
    const Neighbour leader = Ahead(lane, p, self);
    if (!leader.exists()) return;
    const double gap = leader.p - p - 0.5 * (leader.length + vehicle->length);
    const double a = IdmAcceleration(vehicle->v, leader.v, gap, idm);
    tracking_bound =
        std::min(tracking_bound, IdmAcceleration(vehicle->v, leader.v, gap, unbounded));
    if (a < acceleration) {
      acceleration = a;
      binding = leader.vehicle;
    }
  };
  follow(vehicle->lane, vehicle->p);
  if (InOldLane(*vehicle)) follow(vehicle->from_lane, vehicle->p_from);
  if (vehicle->from_lane < 0 && vehicle->reach_lane >= 0) {
    follow(vehicle->reach_lane, vehicle->p_reach);
  }
  const LaneInfo& info = lane_info_[vehicle->lane];
  const bool tracking = vehicle->driver.residual != nullptr && settings_.record_tracking > 0.0 &&
                        !vehicle->ego_affected;
  // A tracking driver whose record drives on in this lane towards its end (a late merge) follows
  // its record there rather than braking for the end: the record shows where it merged. Once the
  // record is in another lane (the change it waits for has not begun), the end holds it back.
  const bool end_ahead = vehicle->from_lane < 0 && info.dead_end &&
                         !(tracking && RecordLane(*vehicle) == vehicle->lane);
  if (end_ahead) {
    const double gap = info.deadline - vehicle->p - 0.5 * vehicle->length;
    const double a = IdmAcceleration(vehicle->v, 0.0, gap, idm);
    tracking_bound = std::min(tracking_bound, IdmAcceleration(vehicle->v, 0.0, gap, unbounded));
    if (a < acceleration) {
      acceleration = a;
      binding = kObstacle;
    }
  }
  if (settings_.yielding && vehicle->from_lane < 0 && !info.dead_end) {
    int merger = kNoVehicle;
    const double a = YieldToMerger(*vehicle, self, &merger);
    // A driver with its record's residual already yields as it did to the recorded mergers;
    // what is new is an ego that is not where the recorded human was.
    const bool new_merger =
        vehicle->driver.residual == nullptr || (merger == kEgo && ego_off_record_);
    if (a < acceleration && new_merger) {
      acceleration = a;
      binding = merger;  // kEgo: the ego is affected below
    }
    if (new_merger) tracking_bound = std::min(tracking_bound, a);
  }
  // The reaction delay of a calibrated driver: the acceleration perceived `delay` steps ago,
  // unless what it perceives now asks for an emergency braking (driver_calibration.h: the same
  // rule the fit assumed).
  double applied = acceleration;
  const int delay = std::min(kMaxDelayFrames,
                             static_cast<int>(std::lround(vehicle->driver.reaction_delay / dt_)));
  if (delay > 0) {
    constexpr int kRing = kMaxDelayFrames + 1;
    vehicle->perceived[vehicle->perceived_count % kRing] = acceleration;
    ++vehicle->perceived_count;
    const int oldest = std::max(0, vehicle->perceived_count - 1 - delay);
    applied = vehicle->perceived[oldest % kRing];
    if (acceleration < kEmergencyDecel) applied = std::min(applied, acceleration);
  }
  const double a_max = vehicle->driver.calibrated ? idm.a_max : settings_.a_max;
  vehicle->a = Clamp(applied, -settings_.max_decel, a_max);
  if (vehicle->driver.residual != nullptr) {
    // What the fit does not explain of the record (as the calibration computed it: after the
    // clamp), within physical limits.
    vehicle->a = Clamp(vehicle->a + vehicle->driver.residual->ResidualAt(CurrentFrame()),
                       -settings_.max_decel, kMaxTrafficAccel);
  }
  vehicle->follows_ego = binding == kEgo;
  if (vehicle->follows_ego && ego_off_record_) vehicle->ego_affected = true;
  if (tracking && !vehicle->ego_affected) {
    vehicle->a = TrackRecord(*vehicle, vehicle->a, tracking_bound);
  }
  return acceleration;
}

bool TrafficModel::OnRecord(int vehicle) const {
  if (vehicle == kNoVehicle || vehicle == kObstacle) return true;
  if (vehicle == kEgo) return !ego_off_record_;
  const Vehicle& other = vehicles_[vehicle];
  if (!other.model) return true;  // replayed
  const auto recorded = recorded_now_.find(other.track_id);
  return recorded != recorded_now_.end() &&
         std::hypot(other.sample.x - recorded->second.x, other.sample.y - recorded->second.y) <=
             settings_.cascade_deviation;
}

int TrafficModel::RecordLane(const Vehicle& vehicle) const {
  const auto recorded = recorded_now_.find(vehicle.track_id);
  return recorded == recorded_now_.end() ? -1 : recorded->second.lane;
}

double TrafficModel::TrackRecord(const Vehicle& vehicle, double a, double bound) const {
  const auto recorded = recorded_now_.find(vehicle.track_id);
  if (recorded == recorded_now_.end()) return a;  // its record ended (or has not begun)
  const AgentSample& r = recorded->second;
  if (r.lane < 0) return a;
  double p_record = r.p;
  if (r.lane != vehicle.lane) {
    // The record is in a neighbour lane (a lane change at another time than recorded): its
    // position along the vehicle's lane.
    const bool neighbour = road_.NeighborAt(r.lane, Side::kLeft, r.p) == vehicle.lane ||
                           road_.NeighborAt(r.lane, Side::kRight, r.p) == vehicle.lane;
    if (!neighbour) return a;
    p_record = r.p + Offset(r.lane, r.p, vehicle.lane);
  }
  const double error = p_record - vehicle.p;
  if (std::abs(error) > kMaxTrackingError) return a;
  // A critically damped pull: position gain w^2, speed gain 2w.
  const double w = settings_.record_tracking;
  const double pull = Clamp(w * w * error + 2.0 * w * (std::hypot(r.vx, r.vy) - vehicle.v),
                            -kMaxTrackingDecel, kMaxTrackingAccel);
  double tracked = a + pull;
  // Never more than IDM allows behind the leaders (a pull back may always brake).
  if (pull > 0.0) tracked = std::min(tracked, std::max(a, bound));
  return Clamp(tracked, -settings_.max_decel, kMaxTrafficAccel);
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

bool TrafficModel::ChangeIsSafe(const Vehicle& vehicle, int self, int target,
                                const LanePoint& point) const {
  const double L = vehicle.length, v = vehicle.v;
  const Neighbour leader = Ahead(target, point.p, self);
  const Neighbour follower = Behind(target, point.p, self);
  const double gap_front = leader.exists() ? leader.p - point.p - 0.5 * (leader.length + L) : kInf;
  const double gap_rear =
      follower.exists() ? point.p - follower.p - 0.5 * (follower.length + L) : kInf;
  if (gap_front < settings_.min_change_gap || gap_rear < settings_.min_change_gap) return false;
  const IdmParams& idm = vehicle.driver.idm;
  if (leader.exists() && IdmAcceleration(v, leader.v, gap_front, idm) < -settings_.b_safe) {
    return false;
  }
  return !follower.exists() ||
         IdmOf(follower.vehicle, follower.v, v, gap_rear) >= -settings_.b_safe;
}

void TrafficModel::StartLaneChange(Vehicle* vehicle, int target, double T) {
  const int self = static_cast<int>(vehicle - vehicles_.data());
  const int lane = vehicle->lane;
  const double p = vehicle->p;
  const LanePoint point = MapNear(lane, p, vehicle->d, target);
  vehicle->heading_offset =
      HeadingOffsetAcross(vehicle->heading_offset, HeadingAngleFast(road_.lane(lane), p),
                          HeadingAngleFast(road_.lane(target), point.p));
  vehicle->from_lane = lane;
  vehicle->p_from = p;
  vehicle->d_from = vehicle->d;
  vehicle->lane = target;
  vehicle->p = point.p;
  vehicle->d = point.d;
  vehicle->maneuver = true;
  vehicle->tau = 0.0;
  vehicle->T = T;
  vehicle->profile = Quintic::To0(vehicle->d, vehicle->d_rate, T);
  ++lane_changes_started_;
  // Visible to the decisions that follow in this step.
  std::vector<Entry>& entries = lanes_[target];
  const Entry entry{vehicle->p, vehicle->v, vehicle->length, self};
  entries.insert(std::upper_bound(entries.begin(), entries.end(), entry,
                                  [](const Entry& x, const Entry& y) {
                                    return x.p != y.p ? x.p < y.p : x.vehicle < y.vehicle;
                                  }),
                 entry);
}

bool TrafficModel::FollowPlan(Vehicle* vehicle) {
  const TrafficDriver& driver = vehicle->driver;
  if (!driver.calibrated || vehicle->plan_abandoned) return false;
  const std::vector<RecordedLaneChange>& plan = *driver.plan;
  const int frame = CurrentFrame();
  const auto abandon = [&] {
    vehicle->plan_abandoned = true;
    ++abandoned_plans_;
    return false;
  };
  while (vehicle->next_plan < plan.size()) {
    const RecordedLaneChange& change = plan[vehicle->next_plan];
    if (change.start_frame > frame) return true;  // not yet due: keeps its lane, as recorded
    const bool busy = vehicle->from_lane >= 0 || vehicle->maneuver;
    if (vehicle->lane == change.to_lane) {  // under way (a take-over mid change) or there
      ++vehicle->next_plan;
      continue;
    }
    if (busy) return true;  // steering back to its lane centre first
    if (vehicle->lane != change.from_lane) return abandon();  // the plan no longer fits
    const double late = (frame - change.start_frame) * dt_;
    if (late > kPlanPatience) return abandon();
    const double p = vehicle->p;
    const Side side = road_.NeighborAt(vehicle->lane, Side::kLeft, p) == change.to_lane
                          ? Side::kLeft
                          : Side::kRight;
    if (road_.NeighborAt(vehicle->lane, side, p) != change.to_lane) return true;  // not beside it
    const int self = static_cast<int>(vehicle - vehicles_.data());
    LanePoint point;
    point.p = p + Offset(vehicle->lane, p, change.to_lane);
    if (!(point.p > 0.0 && point.p < road_.lane(change.to_lane).length())) return true;
    // Where the driver and its new leader and follower are where their records are, the change
    // is the recorded one, as safe as it was (a zipper merge in a queue that ChangeIsSafe's
    // margins would refuse); elsewhere the simulated traffic decides.
    const bool as_recorded = OnRecord(self) &&
                             OnRecord(Ahead(change.to_lane, point.p, self).vehicle) &&
                             OnRecord(Behind(change.to_lane, point.p, self).vehicle);
    if (!as_recorded && !ChangeIsSafe(*vehicle, self, change.to_lane, point)) return true;
    StartLaneChange(vehicle, change.to_lane, std::max(2.0, change.duration - late));
    ++planned_changes_;
    ++vehicle->next_plan;
    return true;
  }
  // Every recorded change done: its lane is kept as recorded, except on a lane that ends (the
  // record left the map before it merged), where MOBIL's mandatory change decides.
  return !lane_info_[vehicle->lane].dead_end;
}

void TrafficModel::Decide(Vehicle* vehicle) {
  if (FollowPlan(vehicle)) return;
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
          leader.exists() ? IdmOf(follower.vehicle, vf, leader.v,
                                  leader.p - follower.p - 0.5 * (leader.length + follower.length))
                          : IdmOf(follower.vehicle, vf, vf, kIdmFreeRoadGap);
      acc.new_follower_after = IdmOf(follower.vehicle, vf, v, gap_rear);
    }
    if (old_follower.exists()) {
      const double vo = old_follower.v;
      const double gap_o = p - old_follower.p - 0.5 * (old_follower.length + L);
      acc.old_follower_now = IdmOf(old_follower.vehicle, vo, v, gap_o);
      acc.old_follower_after = old_leader.exists()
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
    }
  }
  if (best_target < 0) return;
  StartLaneChange(vehicle, best_target, T);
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
  vehicle->heading_offset = HeadingOffsetAcross(
      vehicle->heading_offset, HeadingAngleFast(road_.lane(vehicle->lane), vehicle->p),
      HeadingAngleFast(road_.lane(vehicle->from_lane), back.p));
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
  // A calibrated driver whose recorded change failed leaves the rest to MOBIL.
  if (vehicle->driver.calibrated && !vehicle->plan_abandoned) {
    vehicle->plan_abandoned = true;
    ++abandoned_plans_;
  }
}

void TrafficModel::Integrate(Vehicle* vehicle, double fraction) {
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
  if (fraction < 1.0) {
    // The overlap guard's shortened step (SeparateOverlaps): the vehicle covers only `fraction`
    // of its distance, and its speed and acceleration are those of covering it in the step.
    ds *= fraction;
    v_next = std::max(0.0, std::min(v_next, 2.0 * ds / dt_ - vehicle->v));
    vehicle->a = (v_next - vehicle->v) / dt_;
  }
  const double scale = std::max(kMinFrenetScale, 1.0 - vehicle->d * lane.CurvatureFast(vehicle->p));
  // A lane change moves sideways only while the car moves on: below kMinHeadingSpeed its clock
  // runs at the fraction v / kMinHeadingSpeed (a car at a standstill neither slides sideways nor
  // turns on the spot, which would swing its rear into the neighbour lane).
  const double lateral_progress =
      std::min(1.0, 0.5 * (vehicle->v + std::max(0.0, v_next)) / kMinHeadingSpeed);
  vehicle->p += ds / scale;
  vehicle->v = std::max(0.0, v_next);
  if (vehicle->maneuver) {
    vehicle->tau += fraction * lateral_progress * dt_;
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
      vehicle->d_rate = lateral_progress * vehicle->profile.Rate(vehicle->tau);
      vehicle->d_accel = lateral_progress * lateral_progress * vehicle->profile.Accel(vehicle->tau);
    }
  }
  const double full_offset = std::atan2(vehicle->d_rate, std::max(vehicle->v, kMinHeadingSpeed));
  vehicle->heading_offset =
      fraction < 1.0 ? vehicle->heading_offset + fraction * (full_offset - vehicle->heading_offset)
                     : full_offset;
  if (vehicle->from_lane >= 0) {
    const Lane& from = road_.lane(vehicle->from_lane);
    const LanePoint point =
        from.ProjectNear(lane.ToGlobalFast(vehicle->p, vehicle->d), vehicle->p_from + ds, 10.0);
    vehicle->p_from = point.p;
    vehicle->d_from = point.d;
  }
  if (vehicle->p >= lane.length()) vehicle->alive = false;  // leaves the map
}

}  // namespace merge
