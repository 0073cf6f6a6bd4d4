#include "scenarios/synthetic/paper_traffic.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "utilities/sampling.h"

namespace merge::synthetic {

using sampling::Uniform01;
using sampling::Uniform;
using sampling::ClampedNormal;

Design DesignFor(ScenarioKind kind) {
  Design d;
  switch (kind) {
    case ScenarioKind::kEarlyMerge:
      d.merger_speed = 18.0;
      d.merger_accel = 0.5;
      d.merger_speed_cap = 25.0;
      d.lc_duration = 4.2;
      d.crossing_min = 0.0;
      d.crossing_max = 4.0;
      d.flow_left = 600.0;
      d.flow_right = 450.0;
      d.keys = {{Corridor::kRightMain, 100.0, 23.0, true, 23.0, 0.0, 3.0, false},
                {Corridor::kRightMain, 52.0, 23.0, false, 0.0, 0.0, 1.5, true},
                {Corridor::kRightMain, -90.0, 24.0, false, 24.5, 1.3, 1.5, false}};
      d.min_target_vehicles = 3;
      d.max_target_vehicles = 3;
      break;
    case ScenarioKind::kDenseMerge:
      // A dense platoon in the target lane (33 m between centres, 1.4 s at 23.5 m/s): no gap in
      // it fits the merger, by its rule or by the literature's critical gaps. The follower
      // alongside the merger's arrival (key 4) is a driver who readily moves left (MOBIL
      // threshold 0.2 m/s^2, the merger ahead counting as its leader): the first acceptable gap
      // is the one it leaves when it has gone, and the left lane's traffic decides when.
      d.merger_speed = 22.0;
      d.merger_accel = 0.3;
      d.merger_speed_cap = 24.5;
      d.lc_duration = 4.5;
      d.crossing_min = 6.0;
      d.crossing_max = 8.0;
      d.flow_left = 1300.0;
      d.flow_right = 800.0;
      d.left_speed = 31.0;
      d.keys = {{Corridor::kRightMain, 122.0, 23.5, true, 23.5, 0.0, 3.0, false},
                {Corridor::kRightMain, 82.0, 23.5, false, 0.0, 0.0, 3.0, true},
                {Corridor::kRightMain, 49.0, 23.5, false, 0.0, 0.0, 3.0, true},
                {Corridor::kRightMain, 16.5, 23.5, false, 0.0, 0.0, 3.0, true},
                {Corridor::kRightMain, -16.5, 23.5, false, 0.0, 0.0, 0.2, true},
                {Corridor::kRightMain, -49.5, 23.5, false, 0.0, 0.0, 3.0, true},
                {Corridor::kRightMain, -82.5, 23.5, false, 0.0, 0.0, 3.0, true},
                {Corridor::kRightMain, -118.5, 23.5, true, 0.0, 0.0, 3.0, true}};
      d.min_target_vehicles = 5;
      d.max_target_vehicles = 100;
      d.no_gap_within_reach_for = 5.0;
      break;
    case ScenarioKind::kLetPass:
      d.merger_speed = 20.5;
      d.merger_accel = 0.0;
      d.merger_speed_cap = 20.5;
      d.lc_duration = 4.4;
      d.crossing_min = 6.0;
      d.crossing_max = 9.5;
      d.flow_left = 1000.0;
      d.flow_right = 500.0;
      d.keys = {{Corridor::kRightMain, 190.0, 25.0, false, 25.2, 1.4, 1.5, false},
                {Corridor::kRightMain, -24.0, 26.0, false, 26.3, 1.2, 100.0, false},
                {Corridor::kRightMain, -125.0, 24.5, false, 25.0, 1.5, 1.5, false}};
      d.passing_key = 1;
      d.min_target_vehicles = 2;
      d.max_target_vehicles = 100;
      break;
  }
  return d;
}

bool PaperMergerAccepts(const GapView& gap, double v, double lc_duration) {
  if (gap.has_lead() && (gap.lead_gap < 4.0 || gap.lead_gap + (gap.lead_v - v) * 0.5 * lc_duration <
                                                   std::max(8.0, 0.4 * v))) {
    return false;
  }
  if (gap.has_lag()) {
    IdmParams generic;
    generic.a_max = 1.2;
    generic.a_min = -2.0;
    generic.tau = 1.2;
    generic.d_min = 2.0;
    generic.v_des = 33.0;
    generic.clip_desired_gap = true;
    if (gap.lag_gap < std::max(8.0, 0.5 * gap.lag_v) ||
        IdmAcceleration(gap.lag_v, v, gap.lag_gap, generic) < -2.0) {
      return false;
    }
  }
  return true;
}

bool GapFitsMerger(const LoggedGap& gap, double merger_length, double v, double lc_duration,
                   bool literature) {
  const double room = gap.front - gap.rear - merger_length;  // lead gap + lag gap
  if (room < 0.0) return false;
  if (literature) {
    const double lead = std::isfinite(gap.front) ? kLiteratureCriticalLeadGap * v : 0.0;
    const double lag = std::isfinite(gap.rear) ? kLiteratureCriticalLagGap * gap.lag_v : 0.0;
    return room >= lead + lag;
  }
  if (!std::isfinite(room)) {
    // An open end: the merger can take any lead (lag) gap it likes on that side.
    GapView view;
    if (std::isfinite(gap.front)) view.lead_gap = 1e3, view.lead_v = gap.lead_v;
    if (std::isfinite(gap.rear)) view.lag_gap = 1e3, view.lag_v = gap.lag_v;
    return PaperMergerAccepts(view, v, lc_duration);
  }
  for (double lead = 0.0; lead <= room; lead += 0.25) {
    const GapView view{lead, gap.lead_v, room - lead, gap.lag_v};
    if (PaperMergerAccepts(view, v, lc_duration)) return true;
  }
  return false;
}

double PaperTraffic::CarFollowing(const Agent& a, const Snapshot& snap) const {
  const int pos = snap.Pos(a.uid);
  if (pos < 0) return 0.0;
  const Snap& self = snap.snaps[pos];
  double acc = FollowLeaders(a, snap, pos);
  // Cooperative yielding: a right-lane driver lets a signalling merger in ahead of it if that
  // costs at most its coop_decel.
  if (a.lane == Corridor::kRightMain && !a.in_lc && merger_uid_ >= 0 && !a.merger) {
    const Agent& m = agents_[merger_uid_];
    const int mp = snap.Pos(m.uid);
    if (m.alive && m.indicator && !m.in_lc && m.lane == Corridor::kMerge && mp >= 0) {
      const Snap& ms = snap.snaps[mp];
      const double gap = (ms.s - self.s) - 0.5 * (ms.length + self.length);
      if (gap > 0.0 && gap < 150.0) {
        const double a_coop = IdmAcceleration(self.v, ms.v, gap, a.drv.idm);
        if (a_coop >= -a.drv.coop_decel) acc = std::min(acc, a_coop);
      }
    }
  }
  return acc;
}

double PaperTraffic::MergerScriptAccel(const Agent& a, double t) const {
  // The human holds its ramp speed (a proportional speed keeper), then accelerates as the
  // scenario prescribes up to a cruising speed.
  constexpr double kGain = 0.5;  // [1/s]
  if (t < arrival_time_) return kGain * (design_.merger_speed - a.v);
  if (design_.merger_accel > 0.0 && a.v < design_.merger_speed_cap) return design_.merger_accel;
  const double target = design_.merger_accel > 0.0 ? design_.merger_speed_cap
                                                  : design_.merger_speed;
  return kGain * (target - a.v);
}

void PaperTraffic::Spawn(double t) {
  const double s_spawn = loc_.SimBegin(Corridor::kLeftMain);
  // Background inflow on both main lanes.
  for (int lane_index = 0; lane_index < 2; ++lane_index) {
    const Corridor lane = lane_index == 0 ? Corridor::kLeftMain : Corridor::kRightMain;
    if (t < next_arrival_[lane_index]) continue;
    if (lane == Corridor::kRightMain && t >= block_from_ && t <= block_to_) {
      next_arrival_[lane_index] = block_to_;
      continue;
    }
    if (!pending_valid_[lane_index]) {
      const bool truck = lane == Corridor::kRightMain && Uniform01(rng_) < design_.truck_share;
      pending_truck_[lane_index] = truck;
      pending_driver_[lane_index] = truck ? SampleTruck(rng_) : SampleCar(rng_);
      if (lane == Corridor::kLeftMain) {
        pending_driver_[lane_index].idm.v_des =
            ClampedNormal(rng_, design_.left_speed + 1.0, 3.0, 27.0, 42.0);
      }
      pending_valid_[lane_index] = true;
    }
    const Driver& drv = pending_driver_[lane_index];
    if (TrySpawn(lane, drv, pending_truck_[lane_index], drv.idm.v_des, t, false, false,
                 s_spawn)) {
      pending_valid_[lane_index] = false;
      const double flow = lane == Corridor::kLeftMain ? design_.flow_left : design_.flow_right;
      const double mean = 3600.0 / flow;
      const double h_min = 0.9;
      next_arrival_[lane_index] =
          t + h_min - (mean - h_min) * std::log(1.0 - Uniform01(rng_));
    }
  }
  // Key vehicles.
  for (std::size_t k = 0; k < design_.keys.size(); ++k) {
    if (key_spawned_[k] || t < key_spawn_time_[k]) continue;
    const KeySpec& ks = design_.keys[k];
    Driver drv = ks.truck ? SampleTruck(rng_) : SampleCar(rng_);
    drv.idm.v_des = ks.v_des > 0 ? ks.v_des : ks.v;
    if (ks.tau > 0) drv.idm.tau = ks.tau;
    drv.mobil.threshold = ks.threshold;
    if (ks.equilibrium && k > 0) {
      // IDM equilibrium behind the previous key vehicle at the design spacing:
      // s_e = d*(v, v) / sqrt(1 - (v / v_des)^4) solved for v_des with d* = 0.85 s_e.
      const double spacing = design_.keys[k - 1].rel - ks.rel;
      const double bumper = spacing - 0.5 * ((design_.keys[k - 1].truck ? 10.6 : 4.6) +
                                             (ks.truck ? 10.6 : 4.6));
      const double target = 0.85 * bumper;
      drv.idm.tau = std::clamp((target - drv.idm.d_min) / ks.v, 0.8, 2.2);
      const double d_star = drv.idm.d_min + ks.v * drv.idm.tau;
      const double ratio = std::min(0.95, d_star / bumper);
      drv.idm.v_des = ks.v / std::pow(1.0 - ratio * ratio, 0.25);
      if (ks.truck) drv.idm.v_des = std::min(drv.idm.v_des, 25.5);
    }
    if (TrySpawn(ks.lane, drv, ks.truck, ks.v, t, true, false, s_spawn)) {
      key_spawned_[k] = true;
      key_uid_[k] = agents_.back().uid;
    }
  }
  // The merging human on the ramp.
  if (!merger_spawned_ && t >= merger_spawn_time_) {
    Driver drv = SampleCar(rng_);
    drv.idm.v_des = 33.0;
    drv.idm.tau = 1.2;
    drv.idm.a_max = 1.5;
    drv.idm.a_min = -2.5;
    drv.idm.d_min = 2.0;
    drv.noise_sd = 0.04;
    drv.wander_sd = 0.08;
    drv.lc_duration = design_.lc_duration;
    if (TrySpawn(Corridor::kMerge, drv, false, design_.merger_speed, t, true, true,
                 merger_spawn_s_)) {
      merger_spawned_ = true;
      merger_uid_ = agents_.back().uid;
    }
  }
}

void PaperTraffic::MobilDecisions(const Snapshot& snap, double t) {
  for (Agent& a : agents_) {
    if (!a.alive || a.merger || a.in_lc || t < a.next_mobil) continue;
    a.next_mobil = t + 1.0;
    if (a.lane != Corridor::kLeftMain && a.lane != Corridor::kRightMain) continue;
    if (t - a.last_lc_end < 4.0 || a.s < -900.0 || a.s > loc_.params().road_length - 80.0) continue;
    const int pos = snap.Pos(a.uid);
    if (pos < 0) continue;
    const Snap& self = snap.snaps[pos];
    const Corridor target =
        a.lane == Corridor::kLeftMain ? Corridor::kRightMain : Corridor::kLeftMain;
    const Side side = a.lane == Corridor::kLeftMain ? Side::kRight : Side::kLeft;
    const Neighbour lead = Ahead(snap, pos, Bit(a.lane));
    const Neighbour old_follower = Behind(snap, pos, Bit(a.lane));
    const Neighbour new_lead = Ahead(snap, pos, Bit(target));
    const Neighbour new_follower = Behind(snap, pos, Bit(target));
    if ((new_lead.pos >= 0 && new_lead.gap < 2.0) ||
        (new_follower.pos >= 0 && new_follower.gap < 2.0)) {
      continue;
    }
    MobilAccelerations acc;
    acc.self_now = Idm(a, self.v, lead);
    // Anticipation: a right-lane driver counts a merger on the acceleration lane ahead as a
    // leader it will soon have (the incentive to make room by moving left).
    if (a.lane == Corridor::kRightMain && merger_uid_ >= 0) {
      const Agent& m = agents_[merger_uid_];
      const int mp = snap.Pos(m.uid);
      if (m.alive && m.lane == Corridor::kMerge && !m.in_lc && mp >= 0 &&
          m.s > loc_.params().accel_start - 60.0) {
        const Snap& ms = snap.snaps[mp];
        const double gap = ms.s - self.s - 0.5 * (ms.length + self.length);
        if (gap > 0.0 && gap < 150.0) {
          acc.self_now = std::min(acc.self_now, IdmAcceleration(self.v, ms.v, gap, a.drv.idm));
        }
      }
    }
    MobilChangeTerms(a, snap, pos, lead, old_follower, new_lead, new_follower, &acc);
    const MobilDecision decision = EvaluateMobil(acc, side, a.drv.mobil);
    if (decision.change) StartLaneChange(a, target, a.drv.lc_duration, t);
  }
}

bool PaperTraffic::MergerLogic(const Snapshot& snap, double t, std::string* why) {
  if (merger_uid_ < 0) return true;
  Agent& m = agents_[merger_uid_];
  if (!m.alive) return true;
  if (arrival_frame_ < 0 && m.s >= loc_.params().accel_start) {
    arrival_time_ = t;
    arrival_frame_ = static_cast<int>(std::llround(t / dt_));
  }
  if (arrival_frame_ < 0 || merger_lc_started_) return true;
  // The merger signals from its arrival; one letting a vehicle pass first signals only once
  // that vehicle is ahead (it does not claim the gap in front of it).
  bool passed = true;
  if (design_.passing_key >= 0) {
    const int uid = key_uid_[design_.passing_key];
    passed = uid >= 0 && agents_[uid].alive && agents_[uid].s > m.s;
  }
  if (passed) m.indicator = true;
  const int pos = snap.Pos(m.uid);
  if (pos < 0) return true;
  const double T = design_.lc_duration;
  const Neighbour lead = Ahead(snap, pos, Bit(Corridor::kRightMain));
  const Neighbour follower = Behind(snap, pos, Bit(Corridor::kRightMain));
  if (m.s + m.v * T + 0.5 * design_.merger_accel * T * T > loc_.params().taper_start - 5.0) {
    *why = fmt::format(
        "the merger found no acceptable gap before the taper (last check: leader {} gap {:.1f} m "
        "at {:.1f} m/s, follower {} gap {:.1f} m at {:.1f} m/s, merger {:.1f} m/s)",
        lead.pos >= 0 ? snap.snaps[lead.pos].agent : -1, lead.gap, lead.v,
        follower.pos >= 0 ? snap.snaps[follower.pos].agent : -1, follower.gap, follower.v, m.v);
    return false;
  }
  const bool ok = PaperMergerAccepts(GapOf(lead, follower), m.v, T);
  if (!ok) return true;
  merger_lc_started_ = true;
  StartLaneChange(m, Corridor::kRightMain, T, t);
  summary_.lane_change_start_time = t - arrival_time_;
  summary_.lane_change_duration = T;
  summary_.front_gap_at_start = lead.pos >= 0 ? lead.gap : kInf;
  summary_.rear_gap_at_start = follower.pos >= 0 ? follower.gap : kInf;
  summary_.lead_speed_at_start = lead.pos >= 0 ? lead.v : 0.0;
  summary_.follower_speed_at_start = follower.pos >= 0 ? follower.v : 0.0;
  return true;
}

bool PaperTraffic::Run(std::string* why) {
  const LocationParams& lp = loc_.params();
  t0_ = -params_.warmup;
  const double t_a = params_.merger_arrival;
  // Key vehicles enter at the upstream end at the time that puts them at their design station
  // when the merger reaches the acceleration lane.
  const double s_spawn = loc_.SimBegin(Corridor::kLeftMain);
  key_spawn_time_.clear();
  for (const KeySpec& k : design_.keys) {
    key_spawn_time_.push_back(t_a - (lp.accel_start + k.rel - s_spawn) / k.v);
  }
  key_spawned_.assign(design_.keys.size(), false);
  key_uid_.assign(design_.keys.size(), -1);
  for (std::size_t k = 0; k < design_.keys.size(); ++k) {
    if (design_.keys[k].lane == Corridor::kRightMain) {
      block_from_ = std::min(block_from_, key_spawn_time_[k] - 22.0);
      block_to_ = std::max(block_to_, key_spawn_time_[k] + 18.0);
    }
  }
  // The merger: constant speed on the ramp, placed so that it reaches accel_start at t_a.
  {
    const double lead_time = 22.0;
    double s = lp.accel_start;
    for (double t = 0; t < lead_time; t += dt_) {
      const double g = std::hypot(1.0 - loc_.ReferenceCurvature(s) *
                                            loc_.CentreOffset(Corridor::kMerge, s),
                                  loc_.CentreSlope(Corridor::kMerge, s));
      s -= design_.merger_speed * dt_ / g;
    }
    merger_spawn_s_ = s;
    merger_spawn_time_ = t_a - lead_time;
  }
  next_arrival_[0] = t0_ + Uniform(rng_, 0.0, 2.0);
  next_arrival_[1] = t0_ + Uniform(rng_, 0.0, 2.0);

  const bool ran = RunSteps(
      t0_, params_.warmup, params_.duration, num_frames_, [&](double t) { Spawn(t); },
      [&](const Snapshot& now, double t) {
        if (!MergerLogic(now, t, why)) return false;
        MobilDecisions(now, t);
        return true;
      },
      [&](const Agent& a, const Snapshot& snap, double) { return CarFollowing(a, snap); },
      [&](const Agent& a, double acc, double t) {
        return a.merger ? std::min(acc, MergerScriptAccel(a, t)) : acc;
      });
  if (!ran) return false;
  if (merger_uid_ < 0 || arrival_frame_ < 0) {
    *why = "the merger did not reach the acceleration lane";
    return false;
  }
  if (!merger_lc_started_) {
    *why = "the merger did not change lanes";
    return false;
  }
  return true;
}

}  // namespace merge::synthetic
