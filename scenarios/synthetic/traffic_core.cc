#include "scenarios/synthetic/traffic_core.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "models/collision.h"
#include "utilities/sampling.h"

namespace merge::synthetic {

using sampling::Uniform;
using sampling::Normal;
using sampling::ClampedNormal;
using sampling::MinimumJerkBlend;
using sampling::kPi;

Driver SampleCar(std::mt19937_64& rng) {
  Driver d;
  d.idm.v_des = ClampedNormal(rng, 33.0, 3.5, 26.0, 42.0);
  d.idm.tau = ClampedNormal(rng, 1.3, 0.25, 0.8, 2.0);
  d.idm.a_max = ClampedNormal(rng, 1.3, 0.3, 0.7, 2.0);
  d.idm.a_min = -ClampedNormal(rng, 2.0, 0.4, 1.2, 3.0);
  d.idm.d_min = Uniform(rng, 1.5, 3.0);
  d.idm.delta = 4.0;
  d.idm.clip_desired_gap = true;
  d.mobil.politeness = Uniform(rng, 0.0, 0.5);
  d.mobil.threshold = Uniform(rng, 0.1, 0.4);
  d.mobil.bias = Uniform(rng, 0.2, 0.4);
  d.mobil.b_safe = Uniform(rng, 2.0, 3.5);
  d.mobil.preferred_side = Side::kRight;
  d.reaction_delay = Uniform(rng, 0.3, 0.8);
  d.noise_sd = Uniform(rng, 0.08, 0.22);
  d.noise_tau = Uniform(rng, 1.5, 4.0);
  d.wander_sd = Uniform(rng, 0.05, 0.18);
  d.wander_tau = Uniform(rng, 3.0, 8.0);
  d.lc_duration = Uniform(rng, 4.0, 6.0);
  d.coop_decel = Uniform(rng, 0.5, 2.0);
  return d;
}

Driver SampleTruck(std::mt19937_64& rng) {
  Driver d = SampleCar(rng);
  d.idm.v_des = ClampedNormal(rng, 23.5, 0.8, 22.0, 25.5);
  d.idm.tau = ClampedNormal(rng, 1.8, 0.25, 1.3, 2.5);
  d.idm.a_max = ClampedNormal(rng, 0.6, 0.1, 0.4, 0.9);
  d.idm.a_min = -ClampedNormal(rng, 1.5, 0.2, 1.0, 2.0);
  d.idm.d_min = Uniform(rng, 2.5, 4.0);
  d.mobil.politeness = Uniform(rng, 0.2, 0.6);
  d.mobil.threshold = Uniform(rng, 0.8, 1.5);
  d.wander_sd = Uniform(rng, 0.03, 0.06);
  d.noise_sd = Uniform(rng, 0.05, 0.12);
  return d;
}

TrafficCore::TrafficCore(const SyntheticLocation& location, std::mt19937_64& rng,
                         double frame_rate, int recording_id)
    : loc_(location), rng_(rng), recording_id_(recording_id), dt_(1.0 / frame_rate) {
  ring_.resize(kSnapshotRing);
}

unsigned TrafficCore::Occupancy(const Agent& a) const {
  unsigned occ = 0;
  const double rel_yaw = a.yaw - loc_.ReferenceHeading(a.s);
  const double half = 0.5 * a.width + 0.5 * a.length * std::abs(std::sin(rel_yaw));
  for (Corridor c : loc_.drive_corridors()) {
    if (a.s < loc_.SimBegin(c) || a.s > loc_.SimEnd(c)) continue;
    const double w = loc_.Width(c, a.s);
    if (w < 0.05) continue;
    const double centre = loc_.CentreOffset(c, a.s);
    const double overlap =
        std::min(centre + 0.5 * w, a.d + half) - std::max(centre - 0.5 * w, a.d - half);
    if (overlap > 0.1) occ |= Bit(c);
  }
  if (a.in_lc) occ |= Bit(a.lc_from) | Bit(a.lc_to);
  return occ;
}

void TrafficCore::BuildSnapshot(Snapshot* snap) const {
  snap->snaps.clear();
  for (const Agent& a : agents_) {
    if (!a.alive) continue;
    snap->snaps.push_back({a.uid, a.s, a.v, a.d, a.length, Occupancy(a)});
  }
  std::sort(snap->snaps.begin(), snap->snaps.end(), [](const Snap& x, const Snap& y) {
    return x.s != y.s ? x.s < y.s : x.agent < y.agent;
  });
  snap->pos_of_agent.assign(agents_.size(), -1);
  for (std::size_t i = 0; i < snap->snaps.size(); ++i) {
    snap->pos_of_agent[snap->snaps[i].agent] = static_cast<int>(i);
  }
}

Neighbour TrafficCore::Ahead(const Snapshot& snap, int pos, unsigned mask) const {
  const Snap& self = snap.snaps[pos];
  const double g = 1.0 - loc_.ReferenceCurvature(self.s) * self.d;
  for (std::size_t k = pos + 1; k < snap.snaps.size(); ++k) {
    const Snap& o = snap.snaps[k];
    if (o.s - self.s > 400.0) break;
    if ((o.occ & mask) == 0) continue;
    return {static_cast<int>(k), (o.s - self.s) * g - 0.5 * (o.length + self.length), o.v};
  }
  return {};
}

Neighbour TrafficCore::Behind(const Snapshot& snap, int pos, unsigned mask) const {
  const Snap& self = snap.snaps[pos];
  const double g = 1.0 - loc_.ReferenceCurvature(self.s) * self.d;
  for (int k = pos - 1; k >= 0; --k) {
    const Snap& o = snap.snaps[k];
    if (self.s - o.s > 400.0) break;
    if ((o.occ & mask) == 0) continue;
    return {k, (self.s - o.s) * g - 0.5 * (o.length + self.length), o.v};
  }
  return {};
}

double TrafficCore::FollowLeaders(const Agent& a, const Snapshot& snap, int pos,
                                  const IdmParams& idm) const {
  const Snap& self = snap.snaps[pos];
  double acc = IdmAcceleration(self.v, self.v, kIdmFreeRoadGap, idm);
  const unsigned attention = Attention(a);
  for (Corridor c : loc_.drive_corridors()) {
    if ((attention & Bit(c)) == 0) continue;
    const Neighbour lead = Ahead(snap, pos, Bit(c));
    if (lead.pos >= 0) acc = std::min(acc, IdmAcceleration(self.v, lead.v, lead.gap, idm));
  }
  return acc;
}

void TrafficCore::MobilChangeTerms(const Agent& a, const Snapshot& snap, int pos,
                                   const Neighbour& lead, const Neighbour& old_follower,
                                   const Neighbour& new_lead, const Neighbour& new_follower,
                                   MobilAccelerations* acc) const {
  const Snap& self = snap.snaps[pos];
  acc->self_after = Idm(a, self.v, new_lead);
  if (new_follower.pos >= 0) {
    const Agent& f = agents_[snap.snaps[new_follower.pos].agent];
    const double vf = snap.snaps[new_follower.pos].v;
    Neighbour f_lead = new_lead;
    if (f_lead.pos >= 0) f_lead.gap = new_lead.gap + new_follower.gap + self.length;
    acc->new_follower_now = Idm(f, vf, f_lead);
    acc->new_follower_after = IdmAcceleration(vf, self.v, new_follower.gap, f.drv.idm);
  }
  if (old_follower.pos >= 0) {
    const Agent& o = agents_[snap.snaps[old_follower.pos].agent];
    const double vo = snap.snaps[old_follower.pos].v;
    acc->old_follower_now = IdmAcceleration(vo, self.v, old_follower.gap, o.drv.idm);
    Neighbour o_lead = lead;
    if (o_lead.pos >= 0) o_lead.gap = lead.gap + old_follower.gap + self.length;
    acc->old_follower_after = Idm(o, vo, o_lead);
  }
}

bool TrafficCore::TrySpawn(Corridor lane, const Driver& drv, bool truck, double v, double t,
                           bool key, bool merger, double s_at) {
  // Nearest vehicle ahead in the lane at the spawn point; the gap is taken conservatively with
  // the longest possible new vehicle (12.5 m), whose size is drawn only once it fits.
  double gap = kInf, v_lead = v;
  for (const Agent& o : agents_) {
    if (!o.alive || (Occupancy(o) & Bit(lane)) == 0) continue;
    const double ds = o.s - s_at;
    if (ds < -20.0) continue;
    const double g = ds - 0.5 * (o.length + 12.5);
    if (g < gap) {
      gap = g;
      v_lead = o.v;
    }
  }
  double v0 = v;
  if (gap < 250.0) v0 = std::min(v0, v_lead + 1.0);
  if (gap < drv.idm.d_min + v0 * drv.idm.tau + 5.0) return false;
  Agent a;
  a.uid = static_cast<int>(agents_.size());
  a.truck = truck;
  a.key = key;
  a.merger = merger;
  a.drv = drv;
  if (truck) {
    a.length = ClampedNormal(rng_, 10.6, 0.8, 9.0, 12.5);
    a.width = ClampedNormal(rng_, 3.2, 0.06, 3.05, 3.35);
  } else {
    a.length = ClampedNormal(rng_, 4.6, 0.3, 3.9, 5.3);
    a.width = ClampedNormal(rng_, 1.95, 0.08, 1.75, 2.15);
  }
  a.s = s_at;
  a.v = v0;
  a.lane = lane;
  a.d = loc_.CentreOffset(lane, s_at);
  a.s_prev = a.s - v0 * dt_;
  a.d_prev = loc_.CentreOffset(lane, a.s_prev);
  a.yaw = loc_.ReferenceHeading(s_at) + std::atan(loc_.CentreSlope(lane, s_at));
  a.next_mobil = t + Uniform(rng_, 1.0, 3.0);
  a.noise = Normal(rng_, 0.0, drv.noise_sd);
  agents_.push_back(a);
  return true;
}

void TrafficCore::StartLaneChange(Agent& a, Corridor to, double duration, double t) {
  a.in_lc = true;
  a.lc_from = a.lane;
  a.lc_to = to;
  a.lc_t0 = t;
  a.lc_T = duration;
  a.lc_off0 = a.wander;
  LaneChangeRecord record;
  record.from = a.lane;
  record.to = to;
  record.start_time = t;
  record.duration = duration;
  record.merger = a.merger;
  lane_changes_.push_back(record);
  lc_agent_.push_back(a.uid);
}

void TrafficCore::Integrate(Agent& a, double t) {
  // A car cannot move sideways on the spot (traffic_core.h: kLateralFullSpeed, kWanderFullSpeed).
  if (a.in_lc && a.v < kLateralFullSpeed) a.lc_t0 += dt_ * (1.0 - a.v / kLateralFullSpeed);
  const double v_new = std::max(0.0, a.v + a.a * dt_);
  const double travelled = a.v + a.a * dt_ < 0.0 && a.a < 0.0
                               ? a.v * a.v / (2.0 * -a.a)
                               : 0.5 * (a.v + v_new) * dt_;
  double slope = 0.0;
  if (a.in_lc) {
    const double w = MinimumJerkBlend((t - a.lc_t0) / a.lc_T);
    slope = (1 - w) * loc_.CentreSlope(a.lc_from, a.s) + w * loc_.CentreSlope(a.lc_to, a.s);
  } else {
    slope = loc_.CentreSlope(a.lane, a.s);
  }
  const double g = std::hypot(1.0 - loc_.ReferenceCurvature(a.s) * a.d, slope);
  a.s_prev = a.s;
  a.d_prev = a.d;
  a.s += travelled / g;
  a.v = v_new;
  const double t_new = t + dt_;
  if (a.in_lc) {
    const double u = (t_new - a.lc_t0) / a.lc_T;
    const double w = MinimumJerkBlend(u);
    a.d = (1 - w) * (loc_.CentreOffset(a.lc_from, a.s) + a.lc_off0) +
          w * loc_.CentreOffset(a.lc_to, a.s);
    if (u >= 1.0) {
      a.in_lc = false;
      a.lane = a.lc_to;
      a.wander = 0.0;
      a.last_lc_end = t_new;
      a.indicator = false;
    }
  } else {
    const double w = loc_.Width(a.lane, a.s);
    const double max_wander = std::max(0.0, 0.5 * (w - a.width) - 0.2);
    const double wander_step =
        -a.wander / a.drv.wander_tau * dt_ +
        a.drv.wander_sd * std::sqrt(2.0 * dt_ / a.drv.wander_tau) * Normal(rng_, 0, 1);
    a.wander += a.v < kWanderFullSpeed ? wander_step * a.v / kWanderFullSpeed : wander_step;
    a.wander = std::clamp(a.wander, -max_wander, max_wander);
    a.d = loc_.CentreOffset(a.lane, a.s) + a.wander;
  }
  const double ds = a.s - a.s_prev;
  const double along = ds * (1.0 - loc_.ReferenceCurvature(a.s) * a.d);
  if (along > 1e-6) {
    // A car turns by at most kMaxCurvature per metre driven, so a nearly standing vehicle keeps
    // its heading (the bound never binds above walking speed).
    constexpr double kMaxCurvature = 0.2;  // [1/m]
    const double target = loc_.ReferenceHeading(a.s) + std::atan2(a.d - a.d_prev, along);
    const double turn = std::remainder(target - a.yaw, 2.0 * kPi);
    const double bound = kMaxCurvature * along;
    a.yaw = std::abs(turn) <= bound ? target : a.yaw + std::copysign(bound, turn);
  }
  a.noise += -a.noise / a.drv.noise_tau * dt_ +
             a.drv.noise_sd * std::sqrt(2.0 * dt_ / a.drv.noise_tau) * Normal(rng_, 0, 1);
  if (a.s > loc_.SimEnd(a.lane) && !a.in_lc) a.alive = false;
}

void TrafficCore::CheckCollisions(double t) {
  std::vector<int> order;
  for (const Agent& a : agents_) {
    if (a.alive) order.push_back(a.uid);
  }
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    return agents_[x].s != agents_[y].s ? agents_[x].s < agents_[y].s : x < y;
  });
  auto box = [&](const Agent& a) {
    return OrientedBox{loc_.ToGlobal(a.s, a.d), a.yaw, a.length, a.width};
  };
  for (std::size_t i = 0; i < order.size(); ++i) {
    const Agent& a = agents_[order[i]];
    const OrientedBox ba = box(a);
    for (std::size_t j = i + 1; j < order.size(); ++j) {
      const Agent& b = agents_[order[j]];
      if (b.s - a.s > 25.0) break;
      const OrientedBox bb = box(b);
      const double sep = BoxSeparation(ba, bb);
      if (std::abs(a.d - b.d) < 0.5 * (a.width + b.width) + 1.0) {
        min_separation_ = std::min(min_separation_, sep);
      }
      if (BoxesOverlap(ba, bb)) {
        auto describe = [](const Agent& x) {
          return fmt::format("{}{} in corridor {}{} at {:.1f} m/s", x.merger ? "merger " : "",
                             x.uid, CorridorIndex(x.lane),
                             x.in_lc ? fmt::format(" changing to {}", CorridorIndex(x.lc_to))
                                     : std::string(),
                             x.v);
        };
        throw GenerationError(fmt::format(
            "synthetic recording {}: vehicles {} and {} overlap at t = {:.2f} s (stations "
            "{:.2f} / {:.2f} m, offsets {:.2f} / {:.2f} m)",
            recording_id_, describe(a), describe(b), t, a.s, b.s, a.d, b.d));
      }
    }
  }
}

void TrafficCore::LogFrame(int frame) {
  const LocationParams& lp = loc_.params();
  for (Agent& a : agents_) {
    if (!a.alive) continue;
    // The drone sees the map area; tracking (and smoothing) runs a little beyond it, so that the
    // written tracks have no smoother start-up transients at the image border.
    constexpr double kMargin = 40.0;  // [m]
    const bool on_ramp = (a.lane == Corridor::kMerge || a.lane == Corridor::kExit) && !a.in_lc;
    const double from = on_ramp ? loc_.MapBegin(a.lane) : 0.0;
    const double to = on_ramp ? loc_.MapEnd(a.lane) : lp.road_length;
    if (a.s < from - kMargin || a.s > to + kMargin) continue;
    const bool visible = a.s >= from && a.s <= to;
    const Vec2 xy = loc_.ToGlobal(a.s, a.d);
    a.log.push_back({frame, xy.x(), xy.y(), a.s, a.d, a.v, a.lane, a.in_lc, a.lc_from, a.lc_to,
                     visible, Occupancy(a)});
  }
}

std::vector<LoggedGap> TargetLaneGaps(const SyntheticLocation& location,
                                      const std::vector<Agent>& agents, int merger_uid,
                                      int frame, Corridor target) {
  auto at = [frame](const Agent& a) -> const Truth* {
    if (a.log.empty() || frame < a.log.front().frame || frame > a.log.back().frame) return nullptr;
    return &a.log[frame - a.log.front().frame];
  };
  const Agent& merger = agents.at(merger_uid);
  const Truth* m = at(merger);
  if (m == nullptr) return {};
  const double g = 1.0 - location.ReferenceCurvature(m->s) * m->d;
  struct Other {
    double rel, half, v;
    int uid;
  };
  std::vector<Other> others;
  for (const Agent& a : agents) {
    const Truth* tr = a.uid == merger_uid ? nullptr : at(a);
    if (tr == nullptr || (tr->occ & Bit(target)) == 0 || std::abs(tr->s - m->s) > 400.0) continue;
    // As TrafficCore::Ahead: the station difference scaled to the merger's offset, lengths not.
    others.push_back({(tr->s - m->s) * g, 0.5 * a.length, tr->v, a.uid});
  }
  std::sort(others.begin(), others.end(),
            [](const Other& x, const Other& y) { return x.rel < y.rel; });
  std::vector<LoggedGap> gaps;
  const double half = 0.5 * merger.length;
  for (std::size_t i = 0; i <= others.size(); ++i) {
    LoggedGap gap;
    if (i > 0) {
      const Other& behind = others[i - 1];
      gap.rear = behind.rel + behind.half;
      gap.lag_v = behind.v;
      gap.lag_uid = behind.uid;
    }
    if (i < others.size()) {
      const Other& ahead = others[i];
      gap.front = ahead.rel - ahead.half;
      gap.lead_v = ahead.v;
      gap.lead_uid = ahead.uid;
    }
    gap.alongside =
        (i == 0 || others[i - 1].rel <= 0.0) && (i == others.size() || others[i].rel > 0.0);
    if (gap.alongside) {
      if (gap.lead_uid >= 0) gap.view.lead_gap = gap.front - half, gap.view.lead_v = gap.lead_v;
      if (gap.lag_uid >= 0) gap.view.lag_gap = -half - gap.rear, gap.view.lag_v = gap.lag_v;
    }
    gaps.push_back(gap);
  }
  return gaps;
}

}  // namespace merge::synthetic
