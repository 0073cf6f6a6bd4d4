#pragma once
// How realistic a traffic mode is (issue 33), after the Waymo Open Sim Agents Challenge (WOSAC,
// Montali et al. 2023): the simulated traffic of N rollouts of a scenario is compared with the
// recorded one, vehicle by vehicle, by how likely the record is under the simulated distribution.
//
// Per recorded vehicle and frame, for the log and for every rollout alike (finite differences of
// the positions and headings at the recording's frame period):
//   kinematic    linear speed, linear acceleration, angular speed, angular acceleration;
//   interactive  distance to the nearest other vehicle (the ego included; signed box separation,
//                negative when overlapping), collision (any overlap during the run), time to
//                collision with the vehicle ahead in its lane (capped at 5 s);
//   map          distance to the road's edge (signed, positive outside: the lane's boundary, or
//                the neighbour lane's on a side that has one), off-road (a vehicle reaching more
//                than 0.5 m past the road's edge during the run).
// The simulated values of a vehicle, pooled over its rollouts and frames, form a histogram with
// fixed bins per feature and additive smoothing (0.1 per bin and rollout, so that N copies of a
// rollout score as the rollout does); the score of a continuous feature
// is exp(mean over the vehicle's recorded frames of log p(recorded value)), of a run-level
// boolean the smoothed Bernoulli probability of the recorded outcome. Feature scores are averaged
// over vehicles; the meta score is WOSAC 2023's weighted sum: speed, acceleration, angular speed,
// angular acceleration 0.05 each (kinematic 0.20), nearest distance 0.10, collision 0.25, time
// to collision 0.10 (interactive 0.45), road edge 0.10, off-road 0.25 (map 0.35). Like WOSAC's,
// the score is bounded by the bins: the log scored against itself does not reach 1 (the
// reference row, which says what "as realistic as the record" reads as).
//
// Only vehicles of the record are scored (the ego is an obstacle, not scored), at the frames
// where the rollout has them too.

#include <array>
#include <string>
#include <vector>

#include "models/road.h"
#include "simulation/trace.h"

namespace merge {

/// The vehicles at each frame (frame k at k x dt), sorted by track id; the ego, when present,
/// as track_id kRealismEgo.
using TrafficFrames = std::vector<std::vector<AgentSample>>;
inline constexpr int kRealismEgo = -1;

enum RealismFeature {
  kSpeed,
  kAcceleration,
  kAngularSpeed,
  kAngularAcceleration,
  kNearestDistance,
  kCollision,
  kTimeToCollision,
  kRoadEdgeDistance,
  kOffRoad,
  kNumRealismFeatures
};
/// "speed", "acceleration", "angular_speed", "angular_acceleration", "nearest_distance",
/// "collision", "ttc", "road_edge_distance", "offroad".
const char* RealismFeatureName(int feature);
/// WOSAC 2023's weight of each feature (they sum to 1).
double RealismWeight(int feature);

/// One scenario: its road, its frame period, the recorded traffic and the simulated rollouts.
struct RealismScenario {
  const Road* road = nullptr;
  double dt = 0.04;
  TrafficFrames log;
  std::vector<TrafficFrames> rollouts;
};

struct RealismScore {
  int scenarios = 0;
  int rollouts = 0;  ///< in all
  int vehicles = 0;  ///< scored
  std::array<double, kNumRealismFeatures> feature{};
  double kinematic = 0.0, interactive = 0.0, map = 0.0;  ///< weighted parts of meta
  double meta = 0.0;
};

/// Scores scenario by scenario, so that a suite's traces need not be held at once.
class RealismAccumulator {
 public:
  /// Adds the vehicles of one scenario (skipped without rollouts or road).
  void Add(const RealismScenario& scenario);
  /// The score over every vehicle added so far (zeros if none).
  RealismScore Score() const;

 private:
  int scenarios_ = 0, rollouts_ = 0, vehicles_ = 0;
  std::array<double, kNumRealismFeatures> sum_{};
  std::array<int, kNumRealismFeatures> count_{};
};

/// The realism of the rollouts of `scenarios` against their logs (vehicles weighted equally).
RealismScore ScoreRealism(const std::vector<RealismScenario>& scenarios);

}  // namespace merge
