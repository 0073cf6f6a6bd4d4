#include "planners/common/merge_policy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

namespace merge {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Below this speed [m/s] the lateral controller treats the ego as creeping at this speed (the
// heading offset needed for a lateral speed is undefined at standstill).
constexpr double kMinLateralControlSpeed = 0.1;
constexpr double kAlignmentStep = 0.5;  // grid of the earliest-alignment search [s]
// A driver creeping slower than this waits for a gap unless it stands at the lane's end.
constexpr double kCreepSpeed = 1.0;        // [m/s]
constexpr double kCreepUrgency = 0.9;
// The approach to a gap's window: a = k_p (p* - p) + k_v (v* - v), critically damped
// (k_v = 2 sqrt(k_p)); k_p = 0.25 / s^2 closes a 20 m offset in about 5 s.
constexpr double kAlignPosition = 0.25;  // [1/s^2]
constexpr double kAlignSpeed = 1.0;      // [1/s]
// The shortest headway the relaxation starts from [s].
constexpr double kMinRelaxTau = 0.3;
// Aim this far inside an open-ended window [m].
constexpr double kOpenWindowMargin = 5.0;

double Floored(double a) { return std::max(a, -20.0); }

double IdmBehind(double p, double v, double length, const LaneVehicle* leader, double t,
                 const IdmParams& idm) {
  if (leader == nullptr) return IdmAcceleration(v, 0.0, kIdmFreeRoadGap, idm);
  return Floored(
      IdmAcceleration(v, leader->v, BumperGap(p, length, leader->PAt(t), leader->length), idm));
}

struct Frame {
  double reserve = 0.0;   // lateral reserve distance before a change at the ego's speed [m]
  double stop_reserve = 0.0;  // ... from a stop [m]
  double p_limit = kInf;  // last source p from which a change still fits
  double urgency = 0.0;
};

Frame MergeFrame(const MergeScene& scene, const PolicyEgo& ego, double theta_max,
                 double dtheta_rate_max) {
  Frame frame;
  const EgoState& s = ego.state;
  const Lane& lane = scene.road().lane(s.lane);
  const double toward = scene.side() == Side::kLeft ? s.d : -s.d;
  const double lateral = std::max(0.0, 0.5 * lane.WidthFast(s.p) - toward);
  frame.stop_reserve = lateral / std::tan(theta_max);
  frame.reserve = frame.stop_reserve + s.v * theta_max / (2.0 * dtheta_rate_max);
  if (std::isfinite(scene.deadline())) {
    frame.p_limit = scene.deadline() - frame.reserve;
    const double from = std::min(scene.change_from(), frame.p_limit - 1.0);
    frame.urgency = std::clamp(1.0 - (frame.p_limit - s.p) / std::max(frame.p_limit - from, 1.0),
                               0.0, 1.0);
  }
  return frame;
}

}  // namespace

double LateralHeadingCommand(double error, double v, double dtheta_held, double period,
                             const LateralControlLimits& limits) {
  const double v_eff = std::max(v, kMinLateralControlSpeed);
  const double magnitude = std::abs(error);
  const double direction = error > 0.0 ? -1.0 : 1.0;  // steer against the error
  const double r = limits.dtheta_rate_max;
  const double T = std::max(period, 0.0);

  double desired = 0.0;
  if (magnitude > 0.0) {
    // Proportional lateral speed, as a heading offset.
    double theta = std::asin(std::min(1.0, limits.k_lateral * magnitude / v_eff));
    // (b) ramp-down bound: theta^2 + r T theta - 2 r |e| / v <= 0.
    const double theta_stop =
        0.5 * (-r * T + std::sqrt(r * r * T * T + 8.0 * r * magnitude / v_eff));
    theta = std::min({theta, theta_stop, limits.dtheta_max});
    desired = direction * theta;
  }
  // (c) |dtheta| grows by at most r T per call; it may shrink (towards 0) at once, so an abort
  // can stop drifting towards the abandoned lane without waiting for a ramp.
  double command = std::clamp(desired, std::min(dtheta_held, 0.0) - r * T,
                              std::max(dtheta_held, 0.0) + r * T);
  command = std::clamp(command, -limits.dtheta_max, limits.dtheta_max);
  // (d) no overshoot within the hold.
  if (T > 0.0) {
    if (magnitude == 0.0) {
      command = 0.0;
    } else if (command * direction > 0.0) {
      const double theta_hold = std::asin(std::min(1.0, magnitude / (v_eff * T)));
      command = direction * std::min(std::abs(command), theta_hold);
    }
  }
  return command;
}

IdmParams MergePolicyParams::Idm() const {
  IdmParams idm;
  idm.a_max = a_max;
  idm.a_min = a_min;
  idm.tau = tau;
  idm.delta = delta;
  idm.d_min = d_min;
  idm.v_des = v_des;
  idm.clip_desired_gap = clip_desired_gap;
  return idm;
}

bool MergePolicyParams::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& what) {
    if (error != nullptr) *error = "MergePolicyParams: " + what;
    return false;
  };
  std::string why;
  if (!Idm().IsValid(&why)) return fail(why);
  if (!acceptance.IsValid(&why)) return fail(why);
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(gap_horizon)) return fail("gap_horizon_s must be > 0");
  if (!non_negative(gap_hysteresis)) return fail("gap_hysteresis_s must be >= 0");
  if (!positive(align_brake)) return fail("align_brake_mps2 must be > 0");
  if (!positive(end_brake)) return fail("end_brake_mps2 must be > 0");
  if (!positive(k_speed)) return fail("k_speed_per_s must be > 0");
  if (!positive(v_max)) return fail("v_max_mps must be > 0");
  if (!non_negative(keep_min_gap)) return fail("keep_min_gap_m must be >= 0");
  if (!positive(keep_brake)) return fail("keep_brake_mps2 must be > 0");
  if (!non_negative(relax_time)) return fail("relax_time_s must be >= 0");
  if (!positive(k_lateral)) return fail("k_lateral_per_s must be > 0");
  if (!(dtheta_max >= 0.1 * yaml::kRadiansPerDegree &&
        dtheta_max <= 45.0 * yaml::kRadiansPerDegree)) {
    return fail("dtheta_max must be in [0.1, 45] deg");
  }
  if (!positive(dtheta_rate_max)) return fail("dtheta_rate_max must be > 0");
  if (!positive(max_jerk)) return fail("max_jerk must be > 0");
  if (!non_negative(lane_overlap)) return fail("lane_overlap must be >= 0");
  if (!non_negative(lateral_anticipation)) return fail("lateral_anticipation_s must be >= 0");
  if (!non_negative(usable_width_margin)) return fail("usable_width_margin must be >= 0");
  return true;
}

std::vector<ReachableGap> ReachableGaps(const MergeScene& scene, const MergePolicyParams& params,
                                        const PolicyEgo& ego, const VehicleLimits& limits,
                                        double t) {
  std::vector<ReachableGap> result;
  if (!scene.needs_change() || ego.state.lane != scene.source_lane()) return result;
  const double theta_max = std::min(params.dtheta_max, limits.dtheta_max);
  const Frame frame = MergeFrame(scene, ego, theta_max, params.dtheta_rate_max);
  const LanePoint q = scene.ToNext(ego.state.p, ego.state.d);
  const double p_limit_next =
      std::isfinite(frame.p_limit) ? scene.deadline_in_next() - frame.reserve : kInf;
  LongitudinalReach reach;
  reach.p0 = q.p;
  reach.v0 = ego.state.v;
  reach.a_max = std::min(params.a_max, limits.a_max);
  reach.a_brake = std::max(-params.align_brake, limits.a_min);
  reach.v_max = std::max(params.v_max, ego.state.v);
  const std::vector<LaneVehicle>& vehicles = scene.next_vehicles();
  // Urgency at a next-lane position: it grows as the ego moves down the lane, so a gap too small
  // now may be acceptable where the ego will meet it.
  const double from_next = std::isfinite(scene.change_from()) && std::isfinite(frame.p_limit)
                               ? scene.ToNext(std::min(scene.change_from(), frame.p_limit - 1.0),
                                              0.0).p
                               : q.p;
  const auto urgency_at = [&](double p_next) {
    if (!std::isfinite(p_limit_next)) return 0.0;
    return std::clamp(1.0 - (p_limit_next - p_next) / std::max(p_limit_next - from_next, 1.0),
                      frame.urgency, 1.0);
  };
  for (const Gap& gap : scene.gaps()) {
    const double v_follower = gap.follower >= 0 ? vehicles[gap.follower].v : 0.0;
    const double v_gap = gap.leader >= 0 ? vehicles[gap.leader].v : ego.state.v;
    const auto required = [&](double p_next) {
      const double u = urgency_at(p_next);
      return std::pair<double, double>{params.acceptance.CriticalLead(v_gap, u),
                                       params.acceptance.CriticalLag(v_follower, u)};
    };
    const double when = EarliestAlignment(vehicles, gap, reach, ego.length, required,
                                          p_limit_next, params.gap_horizon, kAlignmentStep, t);
    if (std::isfinite(when)) result.push_back(ReachableGap{&gap, when});
  }
  std::stable_sort(result.begin(), result.end(),
                   [](const ReachableGap& a, const ReachableGap& b) { return a.time < b.time; });
  return result;
}

EgoControl DecideMerge(const MergeScene& scene, const MergePolicyParams& params,
                       const MergeProposal& proposal, const PolicyEgo& ego, double t,
                       double period, const VehicleLimits& limits, MergePolicyState* state,
                       std::map<std::string, double>* stats) {
  const EgoState& s = ego.state;
  const IdmParams idm = params.Idm();
  const double theta_max = std::min(params.dtheta_max, limits.dtheta_max);
  const auto stat = [&](const char* key, double value) {
    if (stats != nullptr) (*stats)[key] = value;
  };

  // The headway that does not brake for a gap of `gap` metres at the ego's speed.
  const auto accepted_tau = [&](double gap) {
    return std::clamp(gap / std::max(s.v, 1.0), kMinRelaxTau, params.tau);
  };
  // ---- Own lane.
  const std::vector<LaneVehicle>& own_vehicles = scene.VehiclesOf(s.lane);
  const LaneNeighbours own = NeighboursAt(own_vehicles, s.p, t);
  const double own_gap = own.leader != nullptr ? BumperGap(s.p, ego.length, own.leader->PAt(t),
                                                           own.leader->length)
                                               : kInf;

  // A change in progress ends with the lane switch (or if the ego is somewhere else); after the
  // switch the headway relaxes from the accepted gap's.
  if (state->Changing() && (s.lane == state->to_lane || s.lane != state->from_lane)) {
    if (s.lane == state->to_lane && params.relax_time > 0.0) {
      state->relax_tau = accepted_tau(own_gap);
      state->relax_left = params.relax_time;
    }
    state->from_lane = state->to_lane = -1;
  }
  IdmParams own_idm = idm;
  if (state->relax_left > 0.0) {
    const double progress = 1.0 - state->relax_left / params.relax_time;
    own_idm.tau = state->relax_tau + (params.tau - state->relax_tau) * progress;
    state->relax_left = std::max(0.0, state->relax_left - period);
    stat("relax_tau_s", own_idm.tau);
  }
  // The acceptance rule counted on the ego pulling away from a faster follower at
  // escape_accel: while a change is under way or relaxing, that is done (where the leader is
  // not slower: then IDM behind it decides).
  const auto escaping = [&](double a_lane, const LaneNeighbours& around) {
    if (around.follower == nullptr || around.follower->v <= s.v) return a_lane;
    if (around.leader != nullptr && around.leader->v < s.v) return a_lane;
    return std::max(a_lane, params.acceptance.escape_accel);
  };
  double a = IdmBehind(s.p, s.v, ego.length, own.leader, t, own_idm);
  if (state->relax_left > 0.0) a = escaping(a, own);
  if (own.leader != nullptr) {
    stat("leader_gap_m", BumperGap(s.p, ego.length, own.leader->PAt(t), own.leader->length));
    stat("leader_speed_mps", own.leader->v);
  }
  double lateral_error = s.d;

  const bool on_source = scene.needs_change() && s.lane == scene.source_lane();
  if (on_source) {
    const Frame frame = MergeFrame(scene, ego, theta_max, params.dtheta_rate_max);
    stat("urgency", frame.urgency);
    const LanePoint q = scene.ToNext(s.p, s.d);
    const std::vector<LaneVehicle>& next_vehicles = scene.next_vehicles();
    const LaneNeighbours next = NeighboursAt(next_vehicles, q.p, t);

    // ---- The lane's end: a virtual stopped obstacle (the reserve before a change has started).
    const auto end_acceleration = [&](bool changing) {
      if (!scene.source_ends() || !std::isfinite(scene.deadline())) return kInf;
      const double obstacle = scene.deadline() - (changing ? 0.0 : frame.stop_reserve);
      stat("end_gap_m", obstacle - (s.p + 0.5 * ego.length));
      // Not IDM's comfortable approach (it starts braking ~100 m early and keeps the ego from
      // matching the target lane's speed): brake only once stopping at the obstacle needs
      // align_brake, then with what stopping there needs (a constant deceleration if nothing
      // changes). The gap is taken half a hold ahead (the braking starts within the hold), so a
      // long control period still stops in time.
      const double gap = obstacle - (s.p + 0.5 * ego.length) - 0.5 * s.v * period - params.d_min;
      if (gap <= 0.0) return s.v > 0.0 ? limits.a_min : 0.0;
      const double needed = s.v * s.v / (2.0 * gap);
      if (needed < params.end_brake) return kInf;
      return -needed;
    };

    // ---- A started change: keep it or abort.
    if (state->Changing()) {
      const GapCheck keep = CheckGap(q.p, s.v, ego.length, next.leader, next.follower, t,
                                     frame.urgency, params.acceptance);
      // Once the ego reaches into the next lane, turning back does not undo the cut-in (the
      // follower has reacted or will hit either way): only a closed gap aborts then.
      const Lane& lane = scene.road().lane(s.lane);
      const double toward = scene.side() == Side::kLeft ? s.d : -s.d;
      const bool reaches_in = toward + 0.5 * ego.width > 0.5 * lane.WidthFast(s.p);
      const bool keep_ok = keep.lead_gap >= params.keep_min_gap &&
                           keep.lag_gap >= params.keep_min_gap &&
                           (reaches_in || (keep.follower_brake <= params.keep_brake &&
                                           keep.own_brake <= params.keep_brake));
      if (!keep_ok) {
        state->from_lane = state->to_lane = -1;
        ++state->aborts;
      }
    }

    if (state->Changing() && !proposal.merge) {  // a proposal to stay: abort the change
      state->from_lane = state->to_lane = -1;
      ++state->aborts;
    }
    if (!state->Changing() && proposal.merge) {
      // ---- Gap choice.
      const Gap* gap = proposal.gap;
      double gap_time = 0.0;
      if (gap == nullptr) {
        const std::vector<ReachableGap> reachable = ReachableGaps(scene, params, ego, limits, t);
        if (!reachable.empty()) {
          gap = reachable.front().gap;
          gap_time = reachable.front().time;
          for (const ReachableGap& candidate : reachable) {
            const int f = candidate.gap->follower >= 0
                              ? next_vehicles[candidate.gap->follower].track_id
                              : -1;
            const int l = candidate.gap->leader >= 0 ? next_vehicles[candidate.gap->leader].track_id
                                                     : -1;
            if (f == state->gap_follower_id && l == state->gap_leader_id &&
                candidate.time <= reachable.front().time + params.gap_hysteresis) {
              gap = candidate.gap;
              gap_time = candidate.time;
              break;
            }
          }
        }
      } else {
        gap_time = -1.0;  // fixed: aim by the window now
      }
      if (gap != nullptr) {
        state->gap_follower_id = gap->follower >= 0 ? next_vehicles[gap->follower].track_id : -1;
        state->gap_leader_id = gap->leader >= 0 ? next_vehicles[gap->leader].track_id : -1;
        stat("gap_rank", gap->rank);
        stat("gap_time_s", gap_time);
        const LaneVehicle* gap_leader = gap->leader >= 0 ? &next_vehicles[gap->leader] : nullptr;
        const LaneVehicle* gap_follower =
            gap->follower >= 0 ? &next_vehicles[gap->follower] : nullptr;
        const double scale = proposal.acceptance_scale;
        // The window at the current urgency; if the gap is too small for it, the window it
        // will have further down the lane (u = 1), where the rule may accept it.
        const auto window_at_urgency = [&](double u) {
          const double lead = scale * params.acceptance.CriticalLead(
                                          gap_leader != nullptr ? gap_leader->v : s.v, u);
          const double lag = scale * params.acceptance.CriticalLag(
                                         gap_follower != nullptr ? gap_follower->v : 0.0, u);
          return std::pair<double, double>{lead, lag};
        };
        auto [lead, lag] = window_at_urgency(frame.urgency);
        GapWindow window = WindowAt(next_vehicles, *gap, t, ego.length, lead, lag);
        if (window.Empty()) {
          std::tie(lead, lag) = window_at_urgency(1.0);
          window = WindowAt(next_vehicles, *gap, t, ego.length, lead, lag);
        }
        // ---- Alignment.
        const double v_gap =
            (gap_leader != nullptr ? gap_leader->v : std::max(params.v_des, s.v)) +
            proposal.speed_offset;
        double a_align;
        if (!window.Empty() && q.p >= window.lo && q.p <= window.hi) {
          // Inside: match the gap's speed (not IDM behind its leader: IDM's desired gap at
          // highway speed is larger than the accepted lead gap and would push the ego out).
          a_align = gap_leader != nullptr ? params.k_speed * (v_gap - s.v)
                                          : IdmAcceleration(s.v, 0.0, kIdmFreeRoadGap, idm);
        } else {
          // Head for a point inside the window: at the alignment time if the window is empty
          // now, else the nearer end of the window (moved inside).
          if (window.Empty()) {
            const double horizon = std::max(gap_time, 1.0);
            const GapWindow later =
                WindowAt(next_vehicles, *gap, t + horizon, ego.length, lead, lag);
            const double target_p =
                later.Empty() ? q.p
                              : (std::isfinite(later.lo) && std::isfinite(later.hi)
                                     ? 0.5 * (later.lo + later.hi)
                                     : (std::isfinite(later.lo) ? later.lo + kOpenWindowMargin
                                                                : later.hi - kOpenWindowMargin));
            // The window's own motion is in target_p already (a point at t + horizon).
            a_align = 2.0 * (target_p - q.p - s.v * horizon) / (horizon * horizon);
          } else {
            // A critically damped approach to a point inside the window, which moves at the
            // speed of the vehicle bounding it on the ego's side (there is one: an open end
            // cannot lie between the ego and the window): speed matching first.
            const double width = window.hi - window.lo;
            const double margin = std::isfinite(width) ? std::min(kOpenWindowMargin, 0.3 * width)
                                                       : kOpenWindowMargin;
            const bool behind = q.p < window.lo;
            const double target_p = behind ? window.lo + margin : window.hi - margin;
            const LaneVehicle* bound = behind ? gap_follower : gap_leader;
            const double v_bound = bound->v + proposal.speed_offset;
            a_align = kAlignPosition * (target_p - q.p) + kAlignSpeed * (v_bound - s.v);
          }
        }
        a_align = std::clamp(a_align, -params.align_brake, params.a_max);
        // Never faster than the free-road IDM.
        a_align = std::min(a_align, IdmAcceleration(s.v, 0.0, kIdmFreeRoadGap, idm));
        stat("a_align_mps2", a_align);
        a = std::min(a, a_align);
      }

      // ---- Acceptance of the gap the ego is in.
      const bool room = s.p <= frame.p_limit;
      const bool moving = s.v >= kCreepSpeed || frame.urgency >= kCreepUrgency;
      if (scene.ChangeAllowedAt(s.p) && room && moving) {
        bool in_chosen = true;
        if (proposal.gap != nullptr) {
          const int f = proposal.gap->follower;
          const int l = proposal.gap->leader;
          in_chosen = (f < 0 ? next.follower == nullptr : next.follower == &next_vehicles[f]) &&
                      (l < 0 ? next.leader == nullptr : next.leader == &next_vehicles[l]);
        }
        const GapCheck check = CheckGap(q.p, s.v, ego.length, next.leader, next.follower, t,
                                        frame.urgency, params.acceptance,
                                        proposal.acceptance_scale);
        stat("gap_accepted", check.Accepted() ? 1.0 : 0.0);
        if (std::isfinite(check.lead_gap)) stat("target_leader_gap_m", check.lead_gap);
        if (std::isfinite(check.lag_gap)) stat("target_follower_gap_m", check.lag_gap);
        if (in_chosen && check.Accepted()) {
          state->from_lane = s.lane;
          state->to_lane = scene.next_lane();
        }
      }
    }

    const bool changing = state->Changing();
    // A change is started only where it still fits before the deadline (room), so while it is
    // under way the lane's end does not brake the ego (braking then would let the follower in,
    // and slow the crossing); an abort brings the bound back.
    if (params.end_of_lane_obstacle && !changing) a = std::min(a, end_acceleration(false));
    if (changing) {
      IdmParams change_idm = idm;
      if (next.leader != nullptr) {
        change_idm.tau = accepted_tau(
            BumperGap(q.p, ego.length, next.leader->PAt(t), next.leader->length));
      }
      a = std::min(a, escaping(IdmBehind(q.p, s.v, ego.length, next.leader, t, change_idm),
                               next));
      lateral_error = q.d;
    }
  }
  stat("changing_lane", state->Changing() ? 1.0 : 0.0);
  stat("a_idm_mps2", a);

  // ---- Longitudinal command: limits, jerk.
  double command = std::clamp(a, limits.a_min, limits.a_max);
  const bool urgent = command < params.a_min && command < ego.a;
  if (!urgent) {
    const double step = params.max_jerk * period;
    command = std::clamp(command, ego.a - step, ego.a + step);
    command = std::clamp(command, limits.a_min, limits.a_max);
  }
  // ---- Lateral.
  const double v_hold = std::max(s.v, s.v + 0.5 * command * period);
  const double dtheta = LateralHeadingCommand(
      lateral_error, v_hold, ego.dtheta, period,
      LateralControlLimits{params.k_lateral, theta_max, params.dtheta_rate_max});
  stat("lateral_error_m", lateral_error);
  stat("aborts", state->aborts);
  return EgoControl{command, dtheta};
}

}  // namespace merge
