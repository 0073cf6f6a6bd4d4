#pragma once
// Internal to planners/mpc/ (included by its .cc files only): the steps of MpcPlanner::DoPlan
// (mpc_planner.h describes the method) and the state that flows between them. DoPlan runs, in
// this order: MakeCallSetup, BuildKnotsAndSteps, SetUpCorridor, SetProblemConstants and
// EgoReachableSet (mpc_planner.cc); PredictOthersInFrame and AddObstacleSamples (mpc_scene.cc,
// which also builds the corridor tables); GapWindows and KeepCandidateGaps (mpc_gaps.cc);
// SolveGaps (mpc_solve.cc); ChooseCandidate (mpc_gaps.cc); MakePlanResult (mpc_planner.cc).

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include "models/lane.h"
#include "models/road.h"
#include "planners/mpc/mpc_planner.h"
#include "planners/mpc/mpc_problem.h"
#include "planners/planner.h"

namespace merge::mpc {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kUnbounded = 1e9;        // slot bound "none" [m]
inline constexpr double kPredictionStep = 0.05;  // grid of the others' prediction [s]

// What every step of one planning call reads: the checked observation, the call's control limits
// and the merge frame (the target lane's Frenet frame, mirrored by `side`, mpc_problem.h).
struct CallSetup {
  std::chrono::steady_clock::time_point call_start;
  const Observation& observation;
  const Road& road;
  const EgoObservation& ego;
  int target_index;
  const Lane& target;
  double period;      // control period [s]
  double dtheta_max;  // |dtheta| bound of this call [rad]
  double a_min, a_max;
  bool in_target;        // the ego is already in the target lane
  int source_index;      // the ego's lane, -1 in the target lane
  LanePoint ego_target;  // the ego's (p, d) in the target lane's frame
  double side;           // +1 or -1 (mpc_problem.h)
  Side toward_target;    // from the source
};

// ---------------------------------------------------------------- the corridor (mpc_scene.cc)

// The static part of the corridor (tables over the whole target lane) for a source lane
// (-1: the ego is in the target lane), with `side` as in mpc_problem.h.
Corridor BuildCorridorTables(const Road& road, int target_index, int source_index, double side);

// ---------------------------------------------------------------- the ego (mpc_planner.cc)

// Bounds of the merge-frame p and d the ego can reach by the end of each step (for pruning
// vehicle-step pairs and ranking gaps).
struct ReachableSet {
  std::vector<double> lo, hi, dlo, dhi;  // per step [m]
};

// ---------------------------------------------------------------- the others (mpc_scene.cc)

// A measured vehicle predicted along its lane (it does not react to the ego).
struct PredictedVehicle {
  int track_id = -1;
  int lane = 0;         // lane it is predicted along
  double d_lane = 0.0;  // constant offset from that lane's centre [m]
  double length = 4.5;
  double width = 1.8;
  bool in_target = false;    // counts as a target-lane vehicle for the gaps
  std::vector<double> p, v;  // on its lane at t = i * kPredictionStep

  double PAt(double t) const { return Interpolate(p, t); }
  double VAt(double t) const { return Interpolate(v, t); }

 private:
  static double Interpolate(const std::vector<double>& values, double t) {
    const double x = std::max(0.0, t / kPredictionStep);
    const std::size_t i = static_cast<std::size_t>(x);
    if (i + 1 >= values.size()) return values.back();
    const double f = x - static_cast<double>(i);
    return (1.0 - f) * values[i] + f * values[i + 1];
  }
};

// A predicted vehicle in the merge frame at one time.
struct FramePoint {
  bool valid = false;
  double p = 0.0, d = 0.0, v = 0.0;
};

// The predicted others and their merge-frame samples.
struct OthersInFrame {
  std::vector<PredictedVehicle> vehicles;
  // frame[i][k]: vehicle i now (k = 0) and at the end of step k - 1 (k >= 1).
  std::vector<std::vector<FramePoint>> frame;
};

// Predicts the measured vehicles along their lanes over the horizon and samples them in the
// merge frame at every step's end.
OthersInFrame PredictOthersInFrame(const CallSetup& call, const MpcParams& params,
                                   const MpcProblem& problem);

// Adds to problem->obstacles the vehicle-step pairs the ego's reachable set may come near.
void AddObstacleSamples(const CallSetup& call, const MpcParams& params, const ReachableSet& reach,
                        const OthersInFrame& others, MpcProblem* problem);

// ---------------------------------------------------------------- gaps (mpc_gaps.cc)

// A gap between two target-lane vehicles (or behind the last / ahead of the first) and its window.
struct MpcGap {
  int leader = -1;  // index into the predicted vehicles, -1 for none
  int follower = -1;
  int index = 0;               // position counted from the rear of the sorted target-lane vehicles
  std::vector<double> lo, hi;  // per step [m]
  double rank = kInf;
};

// The gaps of one call and the urgency they were shrunk with.
struct GapSet {
  std::vector<MpcGap> gaps;
  double urgency = 0.0;  // forced-merge urgency at the ego's position now [-]
};

// The target lane's gaps (once the ego is in it, only its own gap) with their p-windows per step,
// shrunk by the forced-merge urgency, and their rank: the distance of the window from the ego's
// constant-speed prediction, + 1e6 if the ego's reachable set never meets the window.
GapSet GapWindows(const CallSetup& call, const MpcParams& params, const MpcProblem& problem,
                  const ReachableSet& reach, const OthersInFrame& others);

// Keeps the best-ranked reachable gaps (at most max_gaps; the best unreachable one if there is
// none; an unbounded window if there is no gap at all).
void KeepCandidateGaps(const MpcParams& params, int num_steps, GapSet* gap_set);

// (leader track id, follower track id), -1 for none: what identifies a gap across calls.
std::pair<int, int> GapKey(const MpcGap& gap, const std::vector<PredictedVehicle>& vehicles);

// ---------------------------------------------------------------- solves (mpc_solve.cc)

// A solution rolled out with the simulator's model and checked against the predicted vehicles and
// the road bounds.
struct CheckResult {
  bool collision_free = true;
  double first_conflict = kInf;  // [s]
  std::vector<PlannedPoint> trajectory;
};

// One gap's solve: the knot controls, Ceres' report, the rollout check and whether the warm start
// was the initial guess.
struct Candidate {
  const MpcGap* gap = nullptr;
  std::vector<double> a, dtheta;
  SolveReport report;
  CheckResult check;
  bool warm = false;
};

// The usable solves of one call (in the order solved) and the totals over all solves.
struct SolveOutcome {
  std::vector<Candidate> candidates;
  bool capped = false;
  int iterations_total = 0;
  double solve_ms = 0.0, jacobian_ms = 0.0, linear_solver_ms = 0.0;
  int jacobian_evaluations = 0;
};

}  // namespace merge::mpc
