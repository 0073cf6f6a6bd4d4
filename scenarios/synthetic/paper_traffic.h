#pragma once
// The paper scenarios' traffic (paper_scenarios.h): two-lane background flow of the traffic core,
// "key" vehicles that the scenario's design places relative to the merger, and the scripted
// human merger, which holds its ramp speed, accelerates as the design prescribes and changes
// lanes at the first gap its gap-acceptance rule (PaperMergerAccepts) accepts: it checks the gap
// alongside at every step from the moment it reaches the acceleration lane, so it lets no
// acceptable gap go by.

#include <random>
#include <string>
#include <vector>

#include "scenarios/synthetic/paper_scenarios.h"
#include "scenarios/synthetic/traffic_core.h"

namespace merge::synthetic {


/// A vehicle placed by the scenario design: its lane, its centre station relative to the merger
/// when the merger reaches the acceleration lane, its speed then.
struct KeySpec {
  Corridor lane = Corridor::kRightMain;
  double rel = 0.0;
  double v = 24.0;
  bool truck = false;
  double v_des = 0.0;      // <= 0: v
  double tau = 0.0;        // <= 0: drawn
  double threshold = 1.5;  // MOBIL threshold (reluctant to leave the lane)
  bool equilibrium = false;  // v_des from the IDM equilibrium with the key vehicle ahead
};

struct Design {
  double merger_speed = 18.0;
  double merger_accel = 0.5;      // after the acceleration lane starts [m/s^2]
  double merger_speed_cap = 25.0;
  double lc_duration = 4.2;       // [s]
  double crossing_min = 0.0, crossing_max = 4.0;  // boundary crossing after arrival [s]
  double flow_left = 700.0, flow_right = 450.0;   // background [veh/h]
  double left_speed = 33.0;
  double truck_share = 0.3;
  std::vector<KeySpec> keys;
  int min_target_vehicles = 3, max_target_vehicles = 3;
  int passing_key = -1;           // index into keys of the vehicle that must pass first
  // For this long after arrival [s], no gap within reach_m of the merger may fit it by the
  // rule or by the literature's critical gaps (GapFitsMerger); 0: no such criterion.
  double no_gap_within_reach_for = 0.0;
  double reach_m = 40.0;
};

/// The scripted human's gap-acceptance rule, for the gap alongside (v: its speed [m/s],
/// lc_duration: its lane change [s]). An absent side accepts.
///   lead: g_lead >= 4 m and g_lead + (v_lead - v) T / 2 >= max(8 m, 0.4 s v): enough headway
///         to the leader once half the change is done, at the present speeds;
///   lag:  g_lag >= max(8 m, 0.5 s v_lag) and a generic IDM follower (a 1.2 m/s^2, b 2 m/s^2,
///         T 1.2 s, s0 2 m, v0 33 m/s) behind the merger brakes by at most 2 m/s^2: a follower
///         closing in fast rejects the gap.
bool PaperMergerAccepts(const GapView& gap, double v, double lc_duration);

/// Critical time gaps to the leader and to the follower of the order that lane-changing models
/// estimate from freeway merges (e.g. Ahmed 1999, Toledo 2003: about 1 s each) [s].
inline constexpr double kLiteratureCriticalLeadGap = 1.0;
inline constexpr double kLiteratureCriticalLagGap = 1.0;

/// Whether the merger (its length and speed) fits somewhere into `gap` by the rule
/// (PaperMergerAccepts at some position inside it) or, with literature = true, by the
/// literature's critical gaps.
bool GapFitsMerger(const LoggedGap& gap, double merger_length, double v, double lc_duration,
                   bool literature);

/// The design of each paper scenario (the numbers the recordings were generated with).
Design DesignFor(ScenarioKind kind);

class PaperTraffic : public TrafficCore {
 public:
  PaperTraffic(const SyntheticLocation& location, const SyntheticScenario& spec,
               const GeneratorParams& params, std::mt19937_64& rng)
      : TrafficCore(location, rng, params.frame_rate, spec.recording_id),
        params_(params),
        design_(DesignFor(spec.kind)) {
    num_frames_ = static_cast<int>(std::llround(params_.duration * params_.frame_rate));
  }

  /// Simulates warm-up and recording; false (and *why) if the merger found no gap or did not
  /// merge. Throws GenerationError on overlapping boxes.
  bool Run(std::string* why);

  int merger_uid() const { return merger_uid_; }
  int arrival_frame() const { return arrival_frame_; }
  const ScenarioSummary& summary() const { return summary_; }

 private:
  double CarFollowing(const Agent& a, const Snapshot& snap) const;
  void Spawn(double t);
  void MobilDecisions(const Snapshot& snap, double t);
  bool MergerLogic(const Snapshot& snap, double t, std::string* why);
  double MergerScriptAccel(const Agent& a, double t) const;

  const GeneratorParams& params_;
  Design design_;
  int num_frames_ = 0;
  double t0_ = 0.0;
  // Spawning.
  double next_arrival_[2] = {0, 0};
  bool pending_valid_[2] = {false, false};
  Driver pending_driver_[2];
  bool pending_truck_[2] = {false, false};
  double block_from_ = kInf, block_to_ = -kInf;  // right-lane background blocked
  std::vector<double> key_spawn_time_;
  std::vector<bool> key_spawned_;
  std::vector<int> key_uid_;
  double merger_spawn_time_ = 0.0, merger_spawn_s_ = 0.0;
  bool merger_spawned_ = false;
  int merger_uid_ = -1;
  int arrival_frame_ = -1;
  double arrival_time_ = kInf;
  bool merger_lc_started_ = false;
  ScenarioSummary summary_;
};

}  // namespace merge::synthetic
