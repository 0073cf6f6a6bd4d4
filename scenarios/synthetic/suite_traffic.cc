#include "scenarios/synthetic/suite_traffic.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "utilities/sampling.h"

namespace merge::synthetic {

using sampling::Uniform01;
using sampling::Uniform;
using sampling::ClampedNormal;
using sampling::kPi;
namespace {

// Where traffic enters the simulation: main lanes at their SimBegin, the ramp this far before
// the map's ramp start (on its straight extension).
constexpr double kRampEntryBefore = 150.0;  // [m]
constexpr double kMinHeadway = 0.8;         // [s] of the arrival processes
constexpr double kPlatoonHeadwayMin = 1.8, kPlatoonHeadwayMax = 2.6;  // [s]

// The right lane carries less than the mean lane flow, the left lane more.
double LaneFlowFactor(std::size_t lane, std::size_t lanes) {
  return lane == 0 ? 0.9 : (lane + 1 == lanes ? 1.1 : 1.0);
}

}  // namespace

SuiteTraffic::SuiteTraffic(const SyntheticLocation& location, const TrafficRegime& regime,
                           const SuiteRecordingParams& params, std::mt19937_64& rng)
    : TrafficCore(location, rng, params.frame_rate, params.recording_id),
      regime_(regime),
      params_(params) {
  next_arrival_.assign(loc_.main_lanes().size(), 0.0);
  platoon_left_.assign(loc_.main_lanes().size(), 0);
}

double SuiteTraffic::StopStation() const {
  const LocationParams& p = loc_.params();
  // The end of the parallel part: in the taper the lane soon gets narrower than a car.
  return p.taper_start;
}

double SuiteTraffic::MinimumGap(const MergerTraits& traits, double urgency) {
  return traits.g_min * (1.0 - 0.6 * urgency);  // at the lane's end: 0.8-1.6 m
}

double SuiteTraffic::Urgency(double s) const {
  const double length = StopStation() - loc_.params().accel_start;
  return std::clamp(1.0 - (StopStation() - s) / length, 0.0, 1.0);
}

Driver SuiteTraffic::MainDriver(Corridor lane, bool truck) {
  if (truck) {
    Driver d = SampleTruck(rng_);
    d.coop_decel *= regime_.coop_scale;
    return d;
  }
  Driver d = SampleCar(rng_);
  const double bonus = lane == Corridor::kLeftMain     ? 2.0
                       : lane == Corridor::kMiddleMain ? 1.0
                                                       : 0.0;
  d.idm.v_des = ClampedNormal(rng_, regime_.car_speed + bonus, 3.0, 22.0, 42.0);
  d.coop_decel *= regime_.coop_scale;
  return d;
}

void SuiteTraffic::Prefill() {
  // Each main lane from downstream to upstream at the regime's spacing (flow / speed, at least
  // a safe following distance), jittered. The ramp fills during the warm-up.
  const LocationParams& lp = loc_.params();
  const std::vector<Corridor>& lanes = loc_.main_lanes();
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const Corridor lane = lanes[i];
    const double factor = LaneFlowFactor(i, lanes.size());
    const double q = regime_.lane_flow * factor / 3600.0;
    const double v = regime_.initial_speed;
    const double spacing = std::max(v / q, 7.0 + 1.4 * v);
    for (double s = lp.road_length + 120.0; s > loc_.SimBegin(lane) + 30.0;) {
      const bool truck = i == 0 && Uniform01(rng_) < regime_.truck_share;
      Driver drv = MainDriver(lane, truck);
      if (TrySpawn(lane, drv, truck, v, t0_, false, false, s)) {
        Agent& a = agents_.back();
        a.exits = i == 0 && loc_.Has(Corridor::kExit) && !truck &&
                  Uniform01(rng_) < regime_.exit_share;
        traits_.emplace_back();
        merger_index_.push_back(-1);
        s -= spacing * Uniform(rng_, 0.75, 1.25);
      } else {
        s -= 4.0;
      }
    }
  }
}

void SuiteTraffic::Spawn(double t) {
  const LocationParams& lp = loc_.params();
  const std::vector<Corridor>& lanes = loc_.main_lanes();
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    if (t < next_arrival_[i]) continue;
    const Corridor lane = lanes[i];
    bool truck = false;
    if (i == 0) {
      if (platoon_left_[i] > 0) {
        truck = true;
      } else {
        // A platoon starts with probability p per arrival; with m trucks per platoon on
        // average the share of trucks is p m / (1 - p + p m), which is truck_share for:
        const double m = 0.5 * (regime_.platoon_min + regime_.platoon_max);
        const double share = regime_.truck_share;
        const double p = share / (m - share * (m - 1.0));
        truck = Uniform01(rng_) < p;
        if (truck) {
          platoon_left_[i] = regime_.platoon_min +
                             static_cast<int>(Uniform01(rng_) *
                                              (regime_.platoon_max - regime_.platoon_min + 1));
        }
      }
    }
    Driver drv = MainDriver(lane, truck);
    const double v = std::min(drv.idm.v_des, regime_.initial_speed + 4.0);
    if (!TrySpawn(lane, drv, truck, v, t, false, false, loc_.SimBegin(lane))) {
      next_arrival_[i] = t + 0.2;  // blocked: try again shortly
      continue;
    }
    Agent& a = agents_.back();
    a.exits = i == 0 && loc_.Has(Corridor::kExit) && !truck &&
              Uniform01(rng_) < regime_.exit_share;
    traits_.emplace_back();
    merger_index_.push_back(-1);
    if (truck && platoon_left_[i] > 0) --platoon_left_[i];
    const double factor = LaneFlowFactor(i, lanes.size());
    const double mean = 3600.0 / (regime_.lane_flow * factor);
    next_arrival_[i] =
        truck && platoon_left_[i] > 0
            ? t + Uniform(rng_, kPlatoonHeadwayMin, kPlatoonHeadwayMax)
            : t + kMinHeadway - (mean - kMinHeadway) * std::log(1.0 - Uniform01(rng_));
  }
  if (t >= next_ramp_arrival_) {
    Driver drv = SampleCar(rng_);
    drv.idm.v_des = ClampedNormal(rng_, 31.0, 3.0, 24.0, 38.0);
    drv.lc_duration = Uniform(rng_, 3.5, 5.5);
    // Drivers accelerate harder on an acceleration lane than in the flow (to reach its speed).
    drv.idm.a_max = Uniform(rng_, 1.5, 2.5);
    MergerTraits traits;
    traits.t_lead = Uniform(rng_, 0.4, 1.0);
    traits.t_lag = Uniform(rng_, 0.5, 1.2);
    traits.g_min = Uniform(rng_, 2.0, 4.0);
    const double s_entry = lp.ramp_start - kRampEntryBefore;
    if (TrySpawn(Corridor::kMerge, drv, false, regime_.ramp_speed, t, false, true, s_entry)) {
      traits_.push_back(traits);
      merger_index_.push_back(static_cast<int>(mergers_.size()));
      MergerRecord record;
      record.uid = agents_.back().uid;
      mergers_.push_back(record);
      const double mean = 3600.0 / regime_.ramp_flow;
      const double h_min = 2.0;
      next_ramp_arrival_ = t + h_min - (mean - h_min) * std::log(1.0 - Uniform01(rng_));
    } else {
      next_ramp_arrival_ = t + 0.2;
    }
  }
}

double SuiteTraffic::CarFollowing(const Agent& a, const Snapshot& snap, double t) const {
  const int pos = snap.Pos(a.uid);
  if (pos < 0) return 0.0;
  const LocationParams& lp = loc_.params();
  const Snap& self = snap.snaps[pos];
  IdmParams idm = a.drv.idm;
  if (regime_.bottleneck_speed > 0.0 && a.s > lp.road_length + 20.0) {
    const double wave = std::sin(2.0 * kPi * t / regime_.bottleneck_period);
    idm.v_des = std::min(idm.v_des, std::max(1.0, regime_.bottleneck_speed +
                                                      regime_.bottleneck_amplitude * wave));
  }
  const bool on_accel_lane = a.merger && a.lane == Corridor::kMerge && !a.in_lc &&
                             a.s > lp.accel_start - 30.0;
  if (on_accel_lane) {
    // Speed adaptation to the target lane alongside.
    const Neighbour lead = Ahead(snap, pos, Bit(Corridor::kRightMain));
    const Neighbour lag = Behind(snap, pos, Bit(Corridor::kRightMain));
    double sum = 0.0;
    int n = 0;
    if (lead.pos >= 0 && lead.gap < 60.0) sum += lead.v, ++n;
    if (lag.pos >= 0 && lag.gap < 60.0) sum += lag.v, ++n;
    if (n > 0) idm.v_des = std::clamp(sum / n + 2.0, 4.0, idm.v_des);
  }
  double acc = FollowLeaders(a, snap, pos, idm);
  if (on_accel_lane) {
    const double gap = StopStation() - a.s - 0.5 * a.length;
    acc = std::min(acc, IdmAcceleration(self.v, 0.0, std::max(gap, 0.1), idm));
    // Gap seeking: while the target-lane vehicle ahead (or alongside) leaves too little room in
    // front, the merger drops back behind it, following it as a virtual leader at a short time
    // gap and braking at most 3 m/s^2 for it.
    if (a.s > lp.accel_start) {
      const Neighbour lead = Ahead(snap, pos, Bit(Corridor::kRightMain));
      const MergerTraits& traits = traits_[a.uid];
      const double u = Urgency(a.s);
      const double need = std::max(MinimumGap(traits, u), traits.t_lead * self.v * (1.0 - 0.7 * u));
      if (lead.pos >= 0 && lead.gap + (lead.v - self.v) < need) {
        IdmParams virtual_leader = idm;
        virtual_leader.tau = 0.6 * idm.tau;
        const double a_gap =
            IdmAcceleration(self.v, lead.v, std::max(lead.gap, 0.5), virtual_leader);
        acc = std::min(acc, std::max(a_gap, -3.0));
      }
    }
  }
  // Yielding: a right-lane driver lets a signalling merger in ahead of it if that costs at most
  // its coop_decel.
  if (a.lane == Corridor::kRightMain && !a.in_lc) {
    const Neighbour m = Ahead(snap, pos, Bit(Corridor::kMerge));
    // Only a merger close ahead and not much slower is let in (a driver does not brake for one
    // far below its speed: that one will merge behind it).
    if (m.pos >= 0 && m.gap > 0.0 && m.gap < 50.0 && m.v > self.v - 5.0) {
      const Agent& merger = agents_[snap.snaps[m.pos].agent];
      if (merger.merger && merger.indicator && !merger.in_lc && merger.lane == Corridor::kMerge) {
        const double a_coop = IdmAcceleration(self.v, m.v, m.gap, idm);
        if (a_coop >= -a.drv.coop_decel) acc = std::min(acc, a_coop);
      }
    }
  }
  return acc;
}

bool SuiteTraffic::MayStartChange(double s, double v, double length, double lc_duration) const {
  const LocationParams& lp = loc_.params();
  // Creeping along the parallel part a driver waits for a better chance; standing at the
  // lane's end it takes any acceptable gap. The car must stay inside the narrowing taper: the
  // change starts before the taper is a tenth in and crosses the boundary before it is 40 % in
  // (the lane is then still 2.25 m wide at 3.75 m). At low speed the lateral profile advances
  // with the speed (TrafficCore::Integrate).
  const double taper = lp.taper_end - lp.taper_start;
  return !((v < 1.0 && Urgency(s) < 0.9) || s + 0.5 * length > lp.taper_start + 0.1 * taper ||
           s + 0.5 * std::max(v, kLateralFullSpeed) * lc_duration > lp.taper_start + 0.4 * taper);
}

bool SuiteTraffic::AcceptsGap(const MergerTraits& traits, double u, double v, const GapView& gap,
                              const IdmParams& own, const IdmParams& follower) {
  const double shrink = 1.0 - 0.7 * u;
  const double g_min = MinimumGap(traits, u);
  if (gap.has_lead() &&
      !(gap.lead_gap >= g_min &&
        gap.lead_gap + (gap.lead_v - v) * 1.0 >= std::max(g_min, traits.t_lead * v * shrink) &&
        IdmAcceleration(v, gap.lead_v, gap.lead_gap, own) >= -3.0)) {
    return false;
  }
  return !gap.has_lag() ||
         (gap.lag_gap >= g_min &&
          gap.lag_gap + (v - gap.lag_v) * 1.0 >=
              std::max(g_min, traits.t_lag * gap.lag_v * shrink) &&
          IdmAcceleration(gap.lag_v, v, gap.lag_gap, follower) >= -(1.5 + 1.5 * u));
}

void SuiteTraffic::MergerDecisions(const Snapshot& snap, double t) {
  const LocationParams& lp = loc_.params();
  for (Agent& a : agents_) {
    if (!a.alive || !a.merger || a.in_lc || a.lane != Corridor::kMerge) continue;
    if (a.s < lp.accel_start + 5.0) continue;
    a.indicator = true;
    const int pos = snap.Pos(a.uid);
    if (pos < 0) continue;
    const double u = Urgency(a.s);
    if (!MayStartChange(a.s, a.v, a.length, a.drv.lc_duration)) continue;
    const Neighbour lead = Ahead(snap, pos, Bit(Corridor::kRightMain));
    const Neighbour lag = Behind(snap, pos, Bit(Corridor::kRightMain));
    const IdmParams& follower =
        lag.pos >= 0 ? agents_[snap.snaps[lag.pos].agent].drv.idm : a.drv.idm;
    const bool ok = AcceptsGap(traits_[a.uid], u, a.v, GapOf(lead, lag), a.drv.idm, follower);
    const double T = a.drv.lc_duration;
    if (!ok) continue;
    StartLaneChange(a, Corridor::kRightMain, T, t);
    MergerRecord& record = mergers_[merger_index_[a.uid]];
    record.lc_start_time = t;
    record.front_gap = lead.pos >= 0 ? lead.gap : kInf;
    record.rear_gap = lag.pos >= 0 ? lag.gap : kInf;
    record.urgency = u;
  }
}

void SuiteTraffic::ExitDecisions(const Snapshot& snap, double t) {
  if (!loc_.Has(Corridor::kExit)) return;
  const LocationParams& lp = loc_.params();
  for (Agent& a : agents_) {
    if (!a.alive || !a.exits || a.in_lc || a.lane != Corridor::kRightMain) continue;
    if (a.s < lp.exit_start + lp.exit_taper) continue;
    // The change ends before the exit ramp bends away from the main lane.
    const double T = std::clamp(a.drv.lc_duration * 0.8, 3.0, 4.5);
    if (a.s + std::max(a.v, kLateralFullSpeed) * T > lp.exit_diverge() - 5.0) continue;
    const int pos = snap.Pos(a.uid);
    if (pos < 0) continue;
    const Neighbour lead = Ahead(snap, pos, Bit(Corridor::kExit));
    const Neighbour lag = Behind(snap, pos, Bit(Corridor::kExit));
    if (lead.pos >= 0 && lead.gap < 5.0 + 0.3 * a.v) continue;
    if (lag.pos >= 0 && lag.gap < 5.0 + 0.5 * lag.v) continue;
    a.indicator = true;
    StartLaneChange(a, Corridor::kExit, T, t);
  }
}

bool SuiteTraffic::Mobil(const Agent& a, const Snapshot& snap, int pos, Corridor target,
                         Side side, MobilDecision* decision) const {
  const Snap& self = snap.snaps[pos];
  const Neighbour lead = Ahead(snap, pos, Bit(a.lane));
  const Neighbour old_follower = Behind(snap, pos, Bit(a.lane));
  const Neighbour new_lead = Ahead(snap, pos, Bit(target));
  const Neighbour new_follower = Behind(snap, pos, Bit(target));
  if ((new_lead.pos >= 0 && new_lead.gap < 2.0) ||
      (new_follower.pos >= 0 && new_follower.gap < 2.0)) {
    return false;
  }
  MobilAccelerations acc;
  acc.self_now = Idm(a, self.v, lead);
  // Anticipation: a right-lane driver counts a merger on the acceleration lane ahead as a leader
  // it will soon have (the incentive to make room by moving left).
  if (a.lane == Corridor::kRightMain) {
    const Neighbour m = Ahead(snap, pos, Bit(Corridor::kMerge));
    if (m.pos >= 0 && m.gap > 0.0 && m.gap < 150.0 && m.v > self.v - 5.0) {
      const Agent& merger = agents_[snap.snaps[m.pos].agent];
      if (merger.merger && merger.lane == Corridor::kMerge && !merger.in_lc &&
          merger.s > loc_.params().accel_start - 60.0) {
        acc.self_now = std::min(acc.self_now, IdmAcceleration(self.v, m.v, m.gap, a.drv.idm));
      }
    }
  }
  MobilChangeTerms(a, snap, pos, lead, old_follower, new_lead, new_follower, &acc);
  *decision = EvaluateMobil(acc, side, a.drv.mobil);
  return true;
}

void SuiteTraffic::MobilDecisions(const Snapshot& snap, double t) {
  const LocationParams& lp = loc_.params();
  const std::vector<Corridor>& lanes = loc_.main_lanes();
  for (Agent& a : agents_) {
    if (!a.alive || a.exits || a.in_lc || t < a.next_mobil) continue;
    a.next_mobil = t + 1.0;
    const auto it = std::find(lanes.begin(), lanes.end(), a.lane);
    if (it == lanes.end()) continue;
    if (t - a.last_lc_end < 4.0 || a.s < -900.0 || a.s > lp.road_length - 80.0) continue;
    const int pos = snap.Pos(a.uid);
    if (pos < 0) continue;
    const std::size_t i = static_cast<std::size_t>(it - lanes.begin());
    MobilDecision best;
    Corridor best_target = a.lane;
    auto consider = [&](std::size_t j, Side side) {
      MobilDecision d;
      if (!Mobil(a, snap, pos, lanes[j], side, &d) || !d.change) return;
      if (best_target == a.lane || d.incentive > best.incentive) {
        best = d;
        best_target = lanes[j];
      }
    };
    // Trucks keep to the right two lanes.
    if (i + 1 < lanes.size() && !(a.truck && i + 2 >= lanes.size() && lanes.size() == 3)) {
      consider(i + 1, Side::kLeft);
    }
    if (i > 0) consider(i - 1, Side::kRight);
    if (best_target != a.lane) StartLaneChange(a, best_target, a.drv.lc_duration, t);
  }
}

void SuiteTraffic::Run() {
  t0_ = -params_.warmup;
  Prefill();
  for (std::size_t i = 0; i < next_arrival_.size(); ++i) {
    next_arrival_[i] = t0_ + Uniform(rng_, 0.0, 2.0);
  }
  next_ramp_arrival_ = t0_ + Uniform(rng_, 0.0, 3.0);
  const int num_frames = static_cast<int>(std::llround(params_.duration * params_.frame_rate));
  RunSteps(
      t0_, params_.warmup, params_.duration, num_frames, [&](double t) { Spawn(t); },
      [&](const Snapshot& now, double t) {
        MergerDecisions(now, t);
        ExitDecisions(now, t);
        MobilDecisions(now, t);
        return true;
      },
      [&](const Agent& a, const Snapshot& snap, double t) { return CarFollowing(a, snap, t); },
      [](const Agent&, double acc, double) { return acc; });
}

}  // namespace merge::synthetic
