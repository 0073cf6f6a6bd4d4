#pragma once
// One closed-loop test harness for the planner tests (idm_mobil, mpc, ompl and the registry-wide
// closed-loop suite): a planner drives the ego on a test road (tests/common/on_ramp.h) against
// constant-speed agents, with a zero-order hold of each control over its period and the ego's
// model integrated at 25 Hz. It counts what the tests check: overlaps with an agent, steps off the
// road, clamped controls, the first lane switch. This is a test rig, not the simulator
// (simulation/simulator.h runs recorded scenarios): no recording, no noise, no traffic model.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "models/collision.h"
#include "models/road.h"
#include "models/vehicle_models.h"
#include "planners/planner.h"
#include "tests/common/on_ramp.h"

namespace merge::testing {

/// One planning call of a closed-loop run: when, the ego then, and the planner's result.
struct ClosedLoopCall {
  double t = 0.0;
  EgoState ego;
  PlanResult result;
};

struct ClosedLoopOptions {
  double period_s = 1.0;     ///< control period [s]
  double sim_step_s = 0.04;  ///< integration step (25 Hz, the recordings' frame period) [s]
  std::uint64_t seed = 1;    ///< the planner's Reset seed
  double budget_ms = -1.0;   ///< per call; < 0: 1000 x period_s
  int target_lane = 1;
  std::string scenario_name = "on_ramp";
  /// Every call must return kOk (else only kError fails the test: a call over its budget on a
  /// loaded or sanitized machine still returns the control it computed).
  bool require_ok = false;
  /// Count the ego at or past the end of lane 0 (the merge lane) as off the road.
  bool end_of_merge_lane_is_off_road = false;
};

class ClosedLoopHarness {
 public:
  /// Drives `planner` (not owned; it must outlive the harness).
  ClosedLoopHarness(Planner& planner, const Road& road, EgoState ego,
                    ClosedLoopOptions options = {})
      : road_(road), options_(std::move(options)), planner_(&planner), ego_(ego) {
    ScenarioContext context;
    context.scenario_name = options_.scenario_name;
    context.road = &road_;
    context.target_lane = options_.target_lane;
    context.control_period = options_.period_s;
    context.ego_length = kEgoLength;
    context.ego_width = kEgoWidth;
    planner_->Reset(options_.seed, context);
  }
  /// Drives and owns `planner`.
  ClosedLoopHarness(std::unique_ptr<Planner> planner, const Road& road, EgoState ego,
                    ClosedLoopOptions options = {})
      : ClosedLoopHarness(*planner, road, ego, std::move(options)) {
    owned_ = std::move(planner);
  }

  std::vector<Agent> agents;

  Observation Observe() const {
    return ObserveAt(road_, t_, ego_, control_, agents, options_.period_s);
  }

  /// One planning call, then the control held for one period.
  const ClosedLoopCall& Step() {
    const Observation observation = Observe();
    const double budget_ms =
        options_.budget_ms < 0.0 ? 1000.0 * options_.period_s : options_.budget_ms;
    PlanResult result = planner_->Plan(observation, PlanningBudget{budget_ms});
    if (options_.require_ok) {
      EXPECT_EQ(result.status, PlanStatus::kOk) << result.message;
    } else {
      EXPECT_NE(result.status, PlanStatus::kError) << result.message;
    }
    const VehicleLimits limits;
    control_.a = std::clamp(result.control.a, limits.a_min, limits.a_max);
    control_.dtheta = std::clamp(result.control.dtheta, -limits.dtheta_max, limits.dtheta_max);
    if (control_.a != result.control.a || control_.dtheta != result.control.dtheta) ++clamps_;
    calls_.push_back(ClosedLoopCall{t_, ego_, std::move(result)});
    const int substeps =
        static_cast<int>(std::ceil(options_.period_s / options_.sim_step_s - 1e-9));
    const double dt = options_.period_s / substeps;
    for (int k = 0; k < substeps; ++k) {
      const int lane_before = ego_.lane;
      ego_ = StepEgo(road_, ego_, control_, dt);
      if (ego_.lane != lane_before && std::isnan(switch_time_)) {
        switch_time_ = t_ + (k + 1) * dt;
        switch_p_on_merge_lane_ = road_.MapToLane(ego_.lane, ego_.p, ego_.d, lane_before).p;
      }
      if (ego_.lane == options_.target_lane) merged_ = true;
      for (Agent& agent : agents) agent.p += agent.v * dt;
      CheckSafety();
    }
    t_ += options_.period_s;
    return calls_.back();
  }

  void RunFor(double seconds) {
    while (t_ < seconds - 1e-9) Step();
  }

  Planner& planner() { return *planner_; }
  const EgoState& ego() const { return ego_; }
  const EgoControl& control() const { return control_; }
  double t() const { return t_; }
  const std::vector<ClosedLoopCall>& calls() const { return calls_; }
  int collisions() const { return collisions_; }          ///< integration steps with an overlap
  int off_road_steps() const { return off_road_steps_; }  ///< integration steps off the road
  int clamps() const { return clamps_; }                  ///< calls whose control was clamped
  bool merged() const { return merged_; }  ///< in the target lane at some integration step
  double switch_time() const { return switch_time_; }  ///< the first lane switch; NaN before
  /// Where the first switch was, on the lane the ego left [m along it]; NaN before.
  double switch_p_on_merge_lane() const { return switch_p_on_merge_lane_; }
  double ego_x() const { return EgoGlobalPose(road_, ego_, 0.0).position.x(); }
  double AgentX(std::size_t i) const {
    return road_.lane(agents[i].lane).Position(agents[i].p).x();
  }

 private:
  void CheckSafety() {
    const OrientedBox ego_box =
        BoxAt(EgoGlobalPose(road_, ego_, control_.dtheta), kEgoLength, kEgoWidth);
    for (const Agent& agent : agents) {
      const NonEgoState state{agent.p, agent.v, agent.lane};
      if (BoxesOverlap(ego_box, BoxAt(NonEgoGlobalPose(road_, state), agent.length, agent.width))) {
        ++collisions_;
      }
    }
    const bool past_end = options_.end_of_merge_lane_is_off_road && ego_.lane == 0 &&
                          ego_.p >= road_.lane(0).length() - 1e-6;
    if (past_end || CheckRoadBounds(road_, ego_, control_.dtheta, kEgoLength, kEgoWidth) !=
                        RoadBound::kInside) {
      ++off_road_steps_;
    }
  }

  const Road& road_;
  ClosedLoopOptions options_;
  std::unique_ptr<Planner> owned_;
  Planner* planner_;
  EgoState ego_;
  EgoControl control_;
  double t_ = 0.0;
  std::vector<ClosedLoopCall> calls_;
  int collisions_ = 0;
  int off_road_steps_ = 0;
  int clamps_ = 0;
  bool merged_ = false;
  double switch_time_ = std::nan("");
  double switch_p_on_merge_lane_ = std::nan("");
};

}  // namespace merge::testing
