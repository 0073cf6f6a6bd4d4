#pragma once
// The generator's traffic simulation core, shared by the paper's scripted scenarios
// (paper_traffic.h) and the suite's recordings (suite_traffic.h): per-driver IDM / MOBIL
// parameters drawn from distributions, a reaction delay (delayed stimulus, a ring of
// snapshots), Ornstein-Uhlenbeck acceleration noise and lateral wander, minimum-jerk lane-change
// profiles, vehicles as oriented boxes whose overlap is an error. Vehicles live in station
// coordinates (s, d) of a SyntheticLocation; a vehicle occupies every corridor its box overlaps.
// Every random number comes from the std::mt19937_64 passed in.

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "models/idm.h"
#include "models/mobil.h"
#include "scenarios/synthetic/location.h"

namespace merge::synthetic {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
/// Below this speed a lane change's lateral profile advances in proportion to the speed (its
/// clock is held back), so that no vehicle moves sideways on the spot [m/s].
inline constexpr double kLateralFullSpeed = 8.0;
/// Below this speed the lateral wander within the lane advances in proportion to it [m/s].
inline constexpr double kWanderFullSpeed = 2.0;

/// Thrown when two vehicles' boxes overlap in the simulation or in the written frames, or when no
/// attempt meets a scenario's criteria.
class GenerationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One driver's parameters, drawn per vehicle.
struct Driver {
  IdmParams idm;
  MobilParams mobil;
  double reaction_delay = 0.5;  ///< [s]
  double noise_sd = 0.15;       ///< OU acceleration noise [m/s^2]
  double noise_tau = 2.5;       ///< its correlation time [s]
  double wander_sd = 0.1;       ///< lateral wander within the lane [m]
  double wander_tau = 5.0;      ///< [s]
  double lc_duration = 5.0;     ///< lateral profile of a lane change [s]
  double coop_decel = 1.5;      ///< deceleration accepted to let a signalling merger in [m/s^2]
};

Driver SampleCar(std::mt19937_64& rng);
Driver SampleTruck(std::mt19937_64& rng);

/// The true state of a vehicle at one written frame.
struct Truth {
  int frame = 0;
  double x = 0, y = 0, s = 0, d = 0, v = 0;
  Corridor lane = Corridor::kRightMain;
  bool in_lc = false;
  Corridor lc_from = Corridor::kRightMain, lc_to = Corridor::kRightMain;
  bool visible = false;  ///< inside the recorded area (else logged only as smoothing margin)
  unsigned occ = 0;  ///< corridors the box overlaps (TrafficCore::Occupancy), as decisions see it
};

struct Agent {
  int uid = 0;
  bool truck = false, merger = false, key = false;
  bool exits = false;  ///< takes the exit (suite traffic)
  double length = 4.5, width = 1.9;
  Driver drv;
  double s = 0, v = 0, a = 0;
  double s_prev = 0, d_prev = 0;
  Corridor lane = Corridor::kRightMain;
  bool in_lc = false;
  Corridor lc_from = Corridor::kRightMain, lc_to = Corridor::kRightMain;
  double lc_t0 = 0, lc_T = 0, lc_off0 = 0;
  double wander = 0, noise = 0, d = 0, yaw = 0;
  double last_lc_end = -1e9, next_mobil = 0;
  bool indicator = false;
  bool alive = true;
  std::vector<Truth> log;
};

struct Snap {
  int agent = 0;
  double s = 0, v = 0, d = 0, length = 0;
  unsigned occ = 0;
};

struct Snapshot {
  std::vector<Snap> snaps;        ///< sorted by s
  std::vector<int> pos_of_agent;  ///< agent uid -> index in snaps, -1 if absent
  int Pos(int uid) const {
    return uid < static_cast<int>(pos_of_agent.size()) ? pos_of_agent[uid] : -1;
  }
};

struct Neighbour {
  int pos = -1;  ///< index into the snapshot
  double gap = kInf;
  double v = 0.0;
};

/// A merger's view of one gap of the target lane: bumper gaps [m] and speeds [m/s] of the
/// vehicle ahead (lead) and behind (lag); an absent side has gap kInf.
struct GapView {
  double lead_gap = kInf, lead_v = 0.0;
  double lag_gap = kInf, lag_v = 0.0;
  bool has_lead() const { return lead_gap < kInf; }
  bool has_lag() const { return lag_gap < kInf; }
};

inline GapView GapOf(const Neighbour& lead, const Neighbour& lag) {
  GapView g;
  if (lead.pos >= 0) g.lead_gap = lead.gap, g.lead_v = lead.v;
  if (lag.pos >= 0) g.lag_gap = lag.gap, g.lag_v = lag.v;
  return g;
}

/// One gap of the target lane at a recorded frame, from the agents' logs (Truth::occ): between
/// the rear of the vehicle ahead and the front of the vehicle behind. Stations relative to the
/// merger's centre, scaled to the merger's lateral offset as TrafficCore's gaps are.
struct LoggedGap {
  double rear = -kInf, front = kInf;  ///< the follower's front, the leader's rear [m]
  double lead_v = 0.0, lag_v = 0.0;   ///< [m/s] (0 where the side is open)
  bool alongside = false;             ///< the merger's centre lies between the two centres
  GapView view;                       ///< alongside: the merger's own bumper gaps
  int lead_uid = -1, lag_uid = -1;    ///< the agents at its ends
};

/// The target lane's gaps near the merger (centres within 400 m, as TrafficCore looks) at
/// `frame`, ordered from behind to ahead; empty if the merger is not logged then.
std::vector<LoggedGap> TargetLaneGaps(const SyntheticLocation& location,
                                      const std::vector<Agent>& agents, int merger_uid,
                                      int frame, Corridor target);

/// One lane change executed in the simulation (true lateral profile).
struct LaneChangeRecord {
  int track_id = -1;        ///< -1 if the vehicle is not in the recording at the change
  Corridor from = Corridor::kRightMain;
  Corridor to = Corridor::kLeftMain;
  double start_time = 0.0;  ///< recording time [s]
  double duration = 0.0;    ///< [s]
  bool merger = false;
};

inline unsigned Bit(Corridor c) { return 1u << CorridorIndex(c); }

/// State and mechanics every traffic simulation of the generator shares; the scenario logic
/// (who enters where, who changes lanes when) lives in the derived simulations.
class TrafficCore {
 public:
  TrafficCore(const SyntheticLocation& location, std::mt19937_64& rng, double frame_rate,
              int recording_id);

  std::vector<Agent>& agents() { return agents_; }
  const std::vector<LaneChangeRecord>& lane_changes() const { return lane_changes_; }
  /// Agent uid per lane_changes() entry.
  const std::vector<int>& lc_agent() const { return lc_agent_; }
  double min_separation() const { return min_separation_; }

 protected:
  static constexpr int kSnapshotRing = 32;  // > max reaction delay / dt

  /// Corridors the agent's box overlaps (and both lanes of a lane change).
  unsigned Occupancy(const Agent& a) const;
  /// Corridors whose vehicles the agent follows.
  unsigned Attention(const Agent& a) const {
    unsigned m = Bit(a.lane);
    if (a.in_lc) m |= Bit(a.lc_from) | Bit(a.lc_to);
    return m;
  }
  void BuildSnapshot(Snapshot* snap) const;
  /// Nearest vehicle ahead / behind within 400 m occupying a corridor of `mask`; bumper gap.
  Neighbour Ahead(const Snapshot& snap, int pos, unsigned mask) const;
  Neighbour Behind(const Snapshot& snap, int pos, unsigned mask) const;
  double Idm(const Agent& a, double v, const Neighbour& lead) const {
    return IdmAcceleration(v, lead.v, lead.pos < 0 ? kIdmFreeRoadGap : lead.gap, a.drv.idm);
  }
  /// IDM towards the nearest leader in every corridor the agent attends to, with the agent's
  /// own parameters or `idm`.
  double FollowLeaders(const Agent& a, const Snapshot& snap, int pos) const {
    return FollowLeaders(a, snap, pos, a.drv.idm);
  }
  double FollowLeaders(const Agent& a, const Snapshot& snap, int pos,
                       const IdmParams& idm) const;
  /// MOBIL's accelerations of a change of `a` (at snapshot position pos) that do not depend on
  /// the scenario: self_after behind the new leader and the new and old followers' now / after
  /// (acc->self_now is the caller's).
  void MobilChangeTerms(const Agent& a, const Snapshot& snap, int pos, const Neighbour& lead,
                        const Neighbour& old_follower, const Neighbour& new_lead,
                        const Neighbour& new_follower, MobilAccelerations* acc) const;
  /// Adds a vehicle at station s_at of `lane` if the gap to the vehicle ahead allows speed v
  /// (reduced to the leader's + 1 m/s when it is near); returns false when it does not fit.
  bool TrySpawn(Corridor lane, const Driver& drv, bool truck, double v, double t, bool key,
                bool merger, double s_at);
  void StartLaneChange(Agent& a, Corridor to, double duration, double t);
  /// Advances one step of the agent's longitudinal state, lateral profile, noise and wander.
  /// Slow vehicles move sideways in proportion to their speed (kLateralFullSpeed,
  /// kWanderFullSpeed) and turn by at most 0.2 rad per metre driven; above walking speed and
  /// 8 m/s (every vehicle of the paper scenarios) neither applies.
  void Integrate(Agent& a, double t);
  /// Throws GenerationError if two boxes overlap; tracks the minimum separation.
  void CheckCollisions(double t);
  /// Appends the agents' true states at recording frame `frame` to their logs (the map area
  /// plus a smoothing margin).
  void LogFrame(int frame);
  /// The delayed-perception acceleration of every live agent: `follow(agent, snapshot)` with
  /// the snapshot of its reaction delay ago, overridden by the present one in an emergency.
  template <typename Follow, typename Script>
  void Accelerations(const Snapshot& now, Follow follow, Script script);
  /// The step loop every simulation shares, from time t0 over warmup + duration: each step
  /// `spawn(t)`, the box check, the log of recording frame (step - warmup / dt) if it is one of
  /// num_frames, a snapshot, `decide(snapshot, t)` (false ends the run: RunSteps returns
  /// false), the accelerations (`follow(agent, snapshot, t)`, then `script(agent, acc, t)`) and
  /// the integration of every live agent.
  template <typename Spawn, typename Decide, typename Follow, typename Script>
  bool RunSteps(double t0, double warmup, double duration, int num_frames, Spawn spawn,
                Decide decide, Follow follow, Script script);

  const SyntheticLocation& loc_;
  std::mt19937_64& rng_;
  int recording_id_ = 0;
  double dt_ = 0.04;
  long step_ = 0;
  std::vector<Agent> agents_;
  std::vector<Snapshot> ring_;
  std::vector<LaneChangeRecord> lane_changes_;
  std::vector<int> lc_agent_;
  double min_separation_ = kInf;
};

template <typename Follow, typename Script>
void TrafficCore::Accelerations(const Snapshot& now, Follow follow, Script script) {
  for (Agent& a : agents_) {
    if (!a.alive) continue;
    const long delay = std::lround(a.drv.reaction_delay / dt_);
    const long delayed_step = std::max(0L, step_ - delay);
    const Snapshot& past = ring_[delayed_step % kSnapshotRing];
    const bool have_past = past.Pos(a.uid) >= 0;
    double acc = follow(a, have_past ? past : now);
    // Emergency: a critical situation now overrides the delayed perception.
    const double acc_now = follow(a, now);
    if (acc_now < -3.0) acc = std::min(acc, acc_now);
    acc = script(a, acc);
    if (acc > -2.0) acc += a.noise;
    a.a = std::clamp(acc, -9.0, a.drv.idm.a_max + 0.5);
  }
}

template <typename Spawn, typename Decide, typename Follow, typename Script>
bool TrafficCore::RunSteps(double t0, double warmup, double duration, int num_frames,
                           Spawn spawn, Decide decide, Follow follow, Script script) {
  const long total_steps = static_cast<long>(std::llround((duration + warmup) / dt_));
  const long frame0_step = static_cast<long>(std::llround(warmup / dt_));
  for (step_ = 0; step_ < total_steps; ++step_) {
    const double t = t0 + static_cast<double>(step_) * dt_;
    spawn(t);
    CheckCollisions(t);
    const long frame = step_ - frame0_step;
    if (frame >= 0 && frame < num_frames) LogFrame(static_cast<int>(frame));
    Snapshot& now = ring_[step_ % kSnapshotRing];
    BuildSnapshot(&now);
    if (!decide(now, t)) return false;
    Accelerations(
        now, [&](const Agent& a, const Snapshot& snap) { return follow(a, snap, t); },
        [&](const Agent& a, double acc) { return script(a, acc, t); });
    for (Agent& a : agents_) {
      if (a.alive) Integrate(a, t);
    }
  }
  return true;
}

}  // namespace merge::synthetic
