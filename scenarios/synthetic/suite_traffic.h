#pragma once
// The scenario suite's traffic (scenarios/suite): one recording of a location in one traffic
// regime, holding many human merging vehicles.
//
// Background: every main lane is filled at the start at the regime's flow and speed (so that no
// long warm-up is needed) and fed at the upstream end by a shifted exponential arrival process;
// drivers are the traffic core's IDM / MOBIL drivers (trucks enter in the right lane, in platoons
// of the regime's size, and keep out of the left lane of three); right-lane drivers anticipate a
// merger ahead (an incentive to move left) and yield to a signalling one within 50 m ahead that
// is not more than 5 m/s slower than they are, when that costs at most their coop_decel. With an
// exit, a share of right-lane drivers moves into the deceleration lane and leaves. Stop-and-go:
// past the end of the map a bottleneck imposes a desired speed oscillating around a low mean, so
// queues and waves run back through the merge zone.
//
// The human mergers (ramp_flow of them per hour) enter the ramp upstream of the map. On the
// acceleration lane each adapts its speed to the target lane (desired speed: the target-lane
// traffic alongside + 2 m/s, capped by its own), signals, and changes lanes at the first gap its
// gap-acceptance rule accepts; if none comes it stops at the end of the parallel part and waits
// (right-lane drivers slower than 5 m/s yield to it there).
// The rule (a forced-merging model: critical gaps that shrink as the lane runs out, cf. Kita
// 1999, Hidas 2005, Marczak et al. 2013): with urgency u = 1 - (lane left to the stop point) /
// (its length from accel_start), in [0, 1],
//   lead:  g_lead + (v_lead - v) * 1 s >= max(g_min', T_lead v (1 - 0.7 u)) and own IDM braking
//          behind the leader >= -3 m/s^2;
//   lag:   g_lag + (v - v_lag) * 1 s >= max(g_min', T_lag v_lag (1 - 0.7 u)) and the follower's
//          IDM braking behind the merger >= -(1.5 + 1.5 u) m/s^2;
//   room:  the car stays inside the narrowing taper: the change starts with the front at most a
//          tenth into the taper and crosses the boundary (its midpoint, reached after T/2 at
//          max(v, 8 m/s): slower, the lateral profile slows down too) before 40 % of it;
//   speed: a driver creeping below 1 m/s waits unless it stands at the lane's end (u >= 0.9);
// with both bumper gaps >= g_min' = g_min (1 - 0.6 u), per-driver T_lead in [0.4, 1.0] s, T_lag
// in [0.5, 1.2] s, g_min in [2, 4] m: short gaps
// are accepted, as real drivers accept them, mostly when the lane runs out. The lane change
// lasts the driver's 3.5-5.5 s; below 8 m/s its lateral profile advances in proportion to the
// speed (traffic_core.h), so nobody moves sideways on the spot.

#include <random>
#include <string>
#include <vector>

#include "scenarios/synthetic/location.h"
#include "scenarios/synthetic/traffic_core.h"

namespace merge::synthetic {

/// A traffic regime. Flows [veh/h], speeds [m/s], times [s].
struct TrafficRegime {
  std::string name = "free";        ///< free, dense, congested, trucks
  double lane_flow = 700.0;         ///< demand per main lane (right lane x 0.9, left x 1.1)
  double ramp_flow = 400.0;         ///< merging vehicles per hour
  double car_speed = 33.0;          ///< mean desired speed of cars
  double initial_speed = 28.0;      ///< speed of the initial fill
  double truck_share = 0.08;        ///< of the right lane's vehicles
  int platoon_min = 1, platoon_max = 1;  ///< trucks arrive in platoons of this many
  double ramp_speed = 20.0;         ///< mergers' speed entering the ramp
  double coop_scale = 1.0;          ///< scales the drivers' coop_decel
  double exit_share = 0.15;         ///< right-lane drivers taking an exit (if there is one)
  // Downstream bottleneck (stop-and-go); off when bottleneck_speed <= 0.
  double bottleneck_speed = 0.0;    ///< mean desired speed past the map's end
  double bottleneck_amplitude = 0.0;
  double bottleneck_period = 60.0;
};

struct SuiteRecordingParams {
  int recording_id = 100;
  double frame_rate = 25.0;  ///< [Hz]
  double duration = 120.0;   ///< recording length [s]
  double warmup = 40.0;      ///< simulated before frame 0 [s]
};

/// Per merging vehicle, what the generator knows (for the tests and the suite's checks).
struct MergerRecord {
  int uid = -1;
  double lc_start_time = -1.0;  ///< recording time of its lane change, -1 if none [s]
  double front_gap = kInf, rear_gap = kInf;  ///< bumper gaps at the lane-change start [m]
  double urgency = 0.0;         ///< u at the lane-change start
};

class SuiteTraffic : public TrafficCore {
 public:
  SuiteTraffic(const SyntheticLocation& location, const TrafficRegime& regime,
               const SuiteRecordingParams& params, std::mt19937_64& rng);

  /// Simulates warm-up and recording (logging the frames). Throws GenerationError on
  /// overlapping boxes.
  void Run();

  const std::vector<MergerRecord>& mergers() const { return mergers_; }

 struct MergerTraits {
    double t_lead = 0.9, t_lag = 1.0, g_min = 3.0;
  };
  /// The gap-acceptance rule of the header comment (lead, lag) for the gap alongside, at
  /// urgency u and the merger's speed v; `own` and `follower` are the merger's and the
  /// follower's IDM parameters. An absent side accepts.
  static bool AcceptsGap(const MergerTraits& traits, double urgency, double v, const GapView& gap,
                         const IdmParams& own, const IdmParams& follower);
  /// The rule's room and speed conditions: whether a merger with its front at s + length / 2,
  /// speed v and a change of lc_duration may start a change here at all.
  bool MayStartChange(double s, double v, double length, double lc_duration) const;
  double Urgency(double s) const;
  const MergerTraits& traits(int uid) const { return traits_.at(uid); }

 private:
  /// The station where a waiting merger's front stops (the end of the parallel part).
  double StopStation() const;
  /// g_min' of the gap-acceptance rule: the smallest bumper gap accepted at this urgency.
  static double MinimumGap(const MergerTraits& traits, double urgency);
  void Prefill();
  void Spawn(double t);
  Driver MainDriver(Corridor lane, bool truck);
  double CarFollowing(const Agent& a, const Snapshot& snap, double t) const;
  void MergerDecisions(const Snapshot& snap, double t);
  void ExitDecisions(const Snapshot& snap, double t);
  void MobilDecisions(const Snapshot& snap, double t);
  /// MOBIL's decision for a change of `a` into `target`; false if a neighbour there is closer
  /// than 2 m (no decision).
  bool Mobil(const Agent& a, const Snapshot& snap, int pos, Corridor target, Side side,
             MobilDecision* decision) const;

  const TrafficRegime& regime_;
  const SuiteRecordingParams& params_;
  double t0_ = 0.0;
  std::vector<double> next_arrival_;   // per main lane (main_lanes() order)
  std::vector<int> platoon_left_;      // trucks still to come in the right lane's platoon
  double next_ramp_arrival_ = 0.0;
  std::vector<MergerTraits> traits_;   // per agent uid
  std::vector<int> merger_index_;      // agent uid -> index into mergers_, -1
  std::vector<MergerRecord> mergers_;
};

}  // namespace merge::synthetic
