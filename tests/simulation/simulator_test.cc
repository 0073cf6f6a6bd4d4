// The closed-loop simulator on the shipped scenarios: the recorded human replays without
// collision and merges; controls are clamped and counted; a non-finite control ends the run as a
// planner error without being integrated; observation noise depends on the seed alone. Traffic
// modes (issue 9): replay is today's behaviour; the same traffic seed gives the same reactive
// traffic; a hybrid vehicle far from the ego replays its track exactly; reactive and hybrid
// traffic has no collisions between two non-ego vehicles on any shipped scenario, with the recorded
// human, with an ego that never merges, and without an ego (where the human's track merges as
// traffic).
#include "simulation/simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "models/collision.h"
#include "scenarios/scenario.h"
#include "utilities/seeds.h"
#include "tests/common/shipped_scenarios.h"

namespace merge {
namespace {


std::shared_ptr<const LoadedScenario> Scenario(int i) { return testing::LoadShippedScenario(i); }

TEST(SimulatorTest, RecordedHumanMergesWithoutCollision) {
  for (int i = 1; i <= 3; ++i) {
    const auto scenario = Scenario(i);
    SimulationSettings settings;
    settings.replay_recorded_ego = true;
    const SimulationTrace trace = RunClosedLoop(*scenario, settings, Controller(), 1);
    EXPECT_EQ(trace.termination, TerminationReason::kDuration) << "scenario " << i;
    EXPECT_TRUE(trace.collisions.empty()) << "scenario " << i;
    EXPECT_EQ(trace.ego.front().lane, scenario->start_lane());
    EXPECT_EQ(trace.ego.back().lane, scenario->target_lane()) << "scenario " << i;
    EXPECT_NE(scenario->start_lane(), scenario->target_lane());
    EXPECT_TRUE(trace.plan_calls.empty());
    EXPECT_EQ(trace.ego.size(), trace.others.size());
  }
}

// nuPlan's classification of a first contact: by the ego's motion first (a standing ego is never
// at fault), then by where the other is; it names whether the other was replayed, so the metrics
// can excuse what the non-reacting log did (metrics/run_metrics.h, excused_collision).
TEST(SimulatorTest, CollisionsAreClassifiedByTheEgosMotionAndTheGeometry) {
  EgoSample ego;  // at the origin, heading along +x, 4.5 m x 2 m
  ego.v = 10.0;
  AgentSample other;
  other.length = 4.5;
  other.width = 2.0;
  const auto at = [&](double x, double y, bool reactive) {
    AgentSample placed = other;
    placed.x = x;
    placed.y = y;
    placed.reactive = reactive;
    return placed;
  };
  CollisionEvent event = ClassifyCollision(3.0, at(-4.0, 0.2, false), ego);
  EXPECT_EQ(event.kind, "rear_end_by_other");
  EXPECT_FALSE(event.at_fault);
  EXPECT_TRUE(event.other_replayed);
  EXPECT_DOUBLE_EQ(event.ego_speed_mps, 10.0);
  EXPECT_DOUBLE_EQ(event.t, 3.0);

  event = ClassifyCollision(3.0, at(4.0, 0.2, true), ego);
  EXPECT_EQ(event.kind, "ego_front");
  EXPECT_TRUE(event.at_fault);
  EXPECT_FALSE(event.other_replayed);

  ego.dtheta = 0.05;  // steering left, into a vehicle on its left
  event = ClassifyCollision(3.0, at(0.5, 1.9, false), ego);
  EXPECT_EQ(event.kind, "lateral_ego_lane_change");
  EXPECT_TRUE(event.at_fault);
  event = ClassifyCollision(3.0, at(0.5, -1.9, false), ego);
  EXPECT_EQ(event.kind, "lateral_by_other");
  EXPECT_FALSE(event.at_fault);

  // The same contact ahead with the ego standing: the other moved into it.
  ego.v = 0.01;
  event = ClassifyCollision(3.0, at(4.0, 0.2, false), ego);
  EXPECT_EQ(event.kind, "stopped_ego");
  EXPECT_FALSE(event.at_fault);
  EXPECT_TRUE(event.other_replayed);
}

TEST(SimulatorTest, MainLanesEndAtTheMapEdgeAndTheRampInATaper) {
  // Past the end of a main lane the ego has left the recorded area (run over, not off-road);
  // past the end of the acceleration lane's taper it is off the road.
  const auto scenario = Scenario(1);
  const Road& road = scenario->road();
  int map_edges = 0, tapers = 0;
  for (int lane = 0; lane < road.num_lanes(); ++lane) {
    if (!road.attributes(lane).ends) continue;
    if (road.attributes(lane).is_onramp) {
      EXPECT_FALSE(LaneEndsAtMapEdge(road, lane)) << "lane " << lane;
      ++tapers;
    } else if (!road.attributes(lane).is_shoulder) {
      EXPECT_TRUE(LaneEndsAtMapEdge(road, lane)) << "lane " << lane;
      ++map_edges;
    }
  }
  EXPECT_EQ(tapers, 1);
  EXPECT_EQ(map_edges, 2);
  EXPECT_EQ(std::string(ToString(TerminationReason::kLeftMap)), "left_map");
}

TEST(SimulatorTest, InitialStateMatchesTheRecordedTrack) {
  const auto scenario = Scenario(1);
  const EgoState& ego = scenario->initial_ego_state();
  EXPECT_NEAR(ego.v, 18.0, 1.0);  // the paper's scenario 1 starts at about 18 m/s
  EXPECT_LT(std::abs(ego.d), 0.5);
  EXPECT_TRUE(scenario->road().attributes(ego.lane).ends);
}

TEST(SimulatorTest, ZeroOrderHoldClampAndPeriod) {
  const auto scenario = Scenario(1);
  SimulationSettings settings;
  settings.control_period = 1.0;
  int calls = 0;
  const Controller controller = [&calls](const Observation& observation) {
    ++calls;
    EXPECT_NEAR(observation.control_period, 1.0, 1e-9);
    EXPECT_GE(observation.target_lane, 0);
    ControlDecision decision;
    decision.control = EgoControl{5.0, 0.0};  // beyond a_max = 2: clamped
    return decision;
  };
  const SimulationTrace trace = RunClosedLoop(*scenario, settings, controller, 3);
  ASSERT_FALSE(trace.plan_calls.empty());
  EXPECT_EQ(static_cast<int>(trace.plan_calls.size()), calls);
  EXPECT_TRUE(trace.plan_calls.front().clamped);
  EXPECT_DOUBLE_EQ(trace.ego[1].a, settings.limits.a_max);
  // Speed grows by a_max dt per step while the control is held.
  EXPECT_NEAR(trace.ego[10].v - trace.ego[0].v, 10 * trace.dt * settings.limits.a_max, 1e-9);
  // One call per control period.
  if (trace.plan_calls.size() > 1) {
    EXPECT_NEAR(trace.plan_calls[1].t - trace.plan_calls[0].t, 1.0, 1e-9);
  }
}

TEST(SimulatorTest, NonFiniteControlIsAPlannerErrorAndNotIntegrated) {
  const auto scenario = Scenario(2);
  const Controller controller = [](const Observation& observation) {
    ControlDecision decision;
    decision.control = EgoControl{observation.time > 1.5 ? std::nan("") : 0.0, 0.0};
    return decision;
  };
  const SimulationTrace trace = RunClosedLoop(*scenario, SimulationSettings{}, controller, 3);
  EXPECT_EQ(trace.termination, TerminationReason::kPlannerError);
  for (const EgoSample& sample : trace.ego) {
    EXPECT_TRUE(std::isfinite(sample.x) && std::isfinite(sample.v) && std::isfinite(sample.a));
  }
  EXPECT_EQ(trace.plan_calls.back().status, PlanCallStatus::kError);
}

TEST(SimulatorTest, ObservationNoiseDependsOnTheSeedAlone) {
  const auto scenario = Scenario(1);
  auto first_observation = [&](std::uint64_t seed) {
    Observation seen;
    bool done = false;
    const Controller controller = [&](const Observation& observation) {
      if (!done) seen = observation;
      done = true;
      return ControlDecision{};
    };
    RunClosedLoop(*scenario, SimulationSettings{}, controller, seed);
    return seen;
  };
  const Observation a = first_observation(11), b = first_observation(11), c = first_observation(12);
  ASSERT_FALSE(a.others.empty());
  ASSERT_EQ(a.others.size(), b.others.size());
  for (std::size_t i = 0; i < a.others.size(); ++i) {
    EXPECT_EQ(a.others[i].position, b.others[i].position);
  }
  EXPECT_NE(a.others[0].position, c.others[0].position);
  // Noise of the configured size: position variance 0.01 m^2 -> errors of centimetres.
  const auto& truth = scenario->replay()[0];
  for (const VehicleMeasurement& m : a.others) {
    for (const AgentSample& agent : truth) {
      if (agent.track_id == m.track_id) {
        EXPECT_LT((m.position - Vec2(agent.x, agent.y)).norm(), 0.6);
      }
    }
  }
}

TEST(SimulatorTest, DrivingStraightOffTheEndOfTheMergeLaneIsOffRoad) {
  const auto scenario = Scenario(1);
  const Controller keep_lane = [](const Observation&) { return ControlDecision{}; };
  SimulationSettings settings;
  settings.lane_end_guard = false;
  const SimulationTrace trace = RunClosedLoop(*scenario, settings, keep_lane, 5);
  // Never changes lane: runs out of the merge lane (or collides) before the duration ends.
  EXPECT_NE(trace.termination, TerminationReason::kDuration);
  for (const EgoSample& sample : trace.ego) EXPECT_EQ(sample.lane, scenario->start_lane());
  for (const PlanCall& call : trace.plan_calls) EXPECT_FALSE(call.safety_override);
}

TEST(SimulatorTest, TheLaneEndGuardStopsAnEgoThatWouldRunOffTheTaper) {
  // The same controller, accelerating, with the simulator's last-resort check (on by default):
  // its control is replaced by braking in time, the ego stops in the merge lane.
  const auto scenario = Scenario(1);
  const Controller speed_up = [](const Observation&) {
    ControlDecision decision;
    decision.control.a = 1.0;
    return decision;
  };
  SimulationSettings settings;
  settings.stop_at_collision = false;
  const SimulationTrace trace = RunClosedLoop(*scenario, settings, speed_up, 5);
  EXPECT_NE(trace.termination, TerminationReason::kOffRoad);
  int overrides = 0;
  for (const PlanCall& call : trace.plan_calls) overrides += call.safety_override ? 1 : 0;
  EXPECT_GT(overrides, 0);
  const EgoSample& last = trace.ego.back();
  EXPECT_EQ(last.lane, scenario->start_lane());
  EXPECT_LT(last.v, 0.1);
  const Lane& lane = scenario->road().lane(scenario->start_lane());
  EXPECT_LE(last.p + 0.5 * scenario->ego_length(),
            LaneStopStation(scenario->road(), scenario->start_lane(), scenario->ego_width()));
  EXPECT_LT(last.p, lane.length());
}

// ---- Traffic modes ------------------------------------------------------------------------------

SimulationSettings TrafficSettingsFor(TrafficMode mode, std::uint64_t seed) {
  SimulationSettings settings;
  settings.traffic.mode = mode;
  settings.traffic_seed = seed;
  return settings;
}

// An ego that keeps the merge lane and brakes to a stop 30 m before its end (never merges): the
// traffic must queue behind it and pass it, not run into it or into each other.
Controller StopBeforeTheLaneEnd() {
  return [](const Observation& o) {
    ControlDecision decision;
    const double remaining = o.road->lane(o.ego.state.lane).length() - 30.0 - o.ego.state.p;
    const double v = o.ego.state.v;
    decision.control.a =
        remaining > 1.0 ? std::clamp(-v * v / (2.0 * remaining), -4.0, 0.5) : -4.0;
    decision.control.dtheta = std::clamp(-0.1 * o.ego.state.d, -0.05, 0.05);
    return decision;
  };
}

TEST(SimulatorTrafficTest, ReplayModeIsTheRecording) {
  const auto scenario = Scenario(2);
  SimulationSettings settings;
  settings.replay_recorded_ego = true;
  settings.traffic_seed = 123;  // unused in replay
  const SimulationTrace trace = RunClosedLoop(*scenario, settings, Controller(), 1);
  EXPECT_EQ(trace.traffic, "replay");
  EXPECT_TRUE(trace.traffic_collisions.empty());
  ASSERT_EQ(trace.others.size(), scenario->replay().size());
  for (std::size_t k = 0; k < trace.others.size(); ++k) {
    ASSERT_EQ(trace.others[k].size(), scenario->replay()[k].size());
    for (std::size_t i = 0; i < trace.others[k].size(); ++i) {
      EXPECT_EQ(trace.others[k][i].x, scenario->replay()[k][i].x);
      EXPECT_FALSE(trace.others[k][i].reactive);
    }
  }
}

TEST(SimulatorTrafficTest, SameSeedSameTrafficAnotherSeedOtherDrivers) {
  const auto scenario = Scenario(2);
  auto run = [&](std::uint64_t seed) {
    SimulationSettings settings = TrafficSettingsFor(TrafficMode::kReactive, seed);
    settings.replay_recorded_ego = true;
    // Drawn drivers: the seed draws them. (Calibrated drivers that track their records drive
    // the same whatever the seed, which only draws what their fit does not: politeness, yield
    // deceleration.)
    settings.traffic.drivers = TrafficDrivers::kDrawn;
    return RunClosedLoop(*scenario, settings, Controller(), 1);
  };
  const SimulationTrace a = run(TrafficSeed(1, "scenario2_dense_merge", 0));
  const SimulationTrace b = run(TrafficSeed(1, "scenario2_dense_merge", 0));
  const SimulationTrace c = run(TrafficSeed(1, "scenario2_dense_merge", 1));
  EXPECT_EQ(a.traffic, "reactive");
  ASSERT_EQ(a.others.size(), b.others.size());
  bool differs = false;
  for (std::size_t k = 0; k < a.others.size(); ++k) {
    ASSERT_EQ(a.others[k].size(), b.others[k].size());
    for (std::size_t i = 0; i < a.others[k].size(); ++i) {
      EXPECT_EQ(a.others[k][i].track_id, b.others[k][i].track_id);
      EXPECT_EQ(a.others[k][i].x, b.others[k][i].x);
      EXPECT_EQ(a.others[k][i].y, b.others[k][i].y);
      EXPECT_EQ(a.others[k][i].lon_accel, b.others[k][i].lon_accel);
      EXPECT_TRUE(a.others[k][i].reactive);
    }
    if (k < c.others.size() && c.others[k].size() == a.others[k].size()) {
      for (std::size_t i = 0; i < a.others[k].size(); ++i) {
        differs = differs || a.others[k][i].x != c.others[k][i].x;
      }
    }
  }
  EXPECT_TRUE(differs);
  // At the first frame every vehicle is at its recorded position (to the lane tables' accuracy).
  for (std::size_t i = 0; i < a.others[0].size(); ++i) {
    EXPECT_NEAR(a.others[0][i].x, scenario->replay()[0][i].x, 1e-3);
    EXPECT_NEAR(a.others[0][i].y, scenario->replay()[0][i].y, 1e-3);
  }
}

TEST(SimulatorTrafficTest, HybridVehicleFarFromTheEgoReplaysItsTrackExactly) {
  for (int i = 1; i <= 3; ++i) {
    const auto scenario = Scenario(i);
    SimulationSettings settings = TrafficSettingsFor(TrafficMode::kHybrid, 5);
    const double reach = settings.traffic.interaction_distance;
    const SimulationTrace trace = RunClosedLoop(*scenario, settings, StopBeforeTheLaneEnd(), 1);
    EXPECT_EQ(trace.traffic, "hybrid");
    std::set<int> switched, far;
    std::map<int, bool> always_far;
    for (std::size_t k = 0; k < trace.others.size(); ++k) {
      std::map<int, const AgentSample*> recorded;
      for (const AgentSample& r : scenario->replay()[k]) recorded[r.track_id] = &r;
      for (const AgentSample& a : trace.others[k]) {
        if (a.reactive) {
          switched.insert(a.track_id);
        } else {
          // Once switched, a vehicle stays model-driven; until then it is its recording.
          EXPECT_EQ(switched.count(a.track_id), 0u) << "track " << a.track_id;
          ASSERT_EQ(recorded.count(a.track_id), 1u);
          const AgentSample& r = *recorded[a.track_id];
          EXPECT_EQ(a.x, r.x);
          EXPECT_EQ(a.y, r.y);
          EXPECT_EQ(a.heading, r.heading);
          EXPECT_EQ(a.vx, r.vx);
        }
        // Far: ahead of the ego by more than the interaction distance along its heading. (The
        // cascade to followers of model-driven vehicles only runs upstream, so a vehicle far
        // behind the ego may switch; one far ahead never does.)
        const EgoSample& e = trace.ego[k];
        const double ahead = (a.x - e.x) * std::cos(e.heading) + (a.y - e.y) * std::sin(e.heading);
        auto [it, inserted] = always_far.emplace(a.track_id, true);
        it->second = it->second && ahead > reach;
      }
    }
    for (const auto& [track, is_far] : always_far) {
      if (is_far) far.insert(track);
    }
    EXPECT_FALSE(switched.empty()) << "scenario " << i << ": the ego interacts with someone";
    ASSERT_FALSE(far.empty()) << "scenario " << i;
    for (const int track : far) EXPECT_EQ(switched.count(track), 0u) << "track " << track;
  }
}

TEST(SimulatorTrafficTest, NoCollisionsBetweenTrafficVehiclesOnTheShippedScenarios) {
  for (int i = 1; i <= 3; ++i) {
    const auto scenario = Scenario(i);
    const std::string name = scenario->spec().name;
    for (const TrafficMode mode : {TrafficMode::kReactive, TrafficMode::kHybrid}) {
      for (int run = 0; run < 4; ++run) {
        const std::uint64_t seed = TrafficSeed(1, name, run);
        const std::string what = std::string(ToString(mode)) + " " + name + " run " +
                                 std::to_string(run);
        // The recorded human as the ego.
        SimulationSettings human = TrafficSettingsFor(mode, seed);
        human.replay_recorded_ego = true;
        const SimulationTrace with_human = RunClosedLoop(*scenario, human, Controller(), 1);
        EXPECT_TRUE(with_human.traffic_collisions.empty()) << what << " (human)";
        // No model-driven vehicle runs into the human. The human cannot react: in scenario 2's
        // platoon (about 1 s headways) a model-driven leader that draws a longer time headway
        // slows down, and the replayed human runs into it (ego_front, at fault).
        for (const CollisionEvent& c : with_human.collisions) {
          EXPECT_TRUE(c.at_fault) << what << " (human): " << c.kind << " with track " << c.track_id
                                  << " at " << c.t << " s";
        }
        if (i != 2) {
          EXPECT_TRUE(with_human.collisions.empty()) << what << " (human)";
        }
        // An ego that never merges and stops on the ramp.
        const SimulationTrace with_stopper =
            RunClosedLoop(*scenario, TrafficSettingsFor(mode, seed), StopBeforeTheLaneEnd(), 1);
        EXPECT_TRUE(with_stopper.traffic_collisions.empty()) << what << " (stopping ego)";
        EXPECT_EQ(with_stopper.termination, TerminationReason::kDuration) << what;
        // No ego: the human's track is traffic too.
        SimulationSettings alone = TrafficSettingsFor(mode, seed);
        alone.ego_absent = true;
        const SimulationTrace traffic_only = RunClosedLoop(*scenario, alone, Controller(), 1);
        EXPECT_FALSE(traffic_only.ego_present);
        EXPECT_TRUE(traffic_only.plan_calls.empty());
        EXPECT_EQ(traffic_only.ego.size(), scenario->replay().size());
        EXPECT_TRUE(traffic_only.traffic_collisions.empty()) << what << " (no ego)";
        for (const AgentSample& a : traffic_only.others.back()) {
          if (a.track_id == scenario->spec().ego_track_id && mode == TrafficMode::kReactive) {
            // The merging human, now model-driven, made its mandatory change.
            EXPECT_TRUE(a.reactive);
            EXPECT_EQ(a.lane, scenario->target_lane()) << what;
          }
        }
      }
    }
  }
}

TEST(SimulatorTrafficTest, WithoutAnEgoTheHumansTrackIsTraffic) {
  const auto scenario = Scenario(1);
  SimulationSettings settings;
  settings.ego_absent = true;  // replay
  const SimulationTrace trace = RunClosedLoop(*scenario, settings, Controller(), 1);
  bool seen = false;
  for (std::size_t k = 0; k < trace.others.size(); ++k) {
    EXPECT_EQ(trace.ego[k].lane, -1);
    for (const AgentSample& a : trace.others[k]) {
      if (a.track_id != scenario->spec().ego_track_id) continue;
      seen = true;
      EXPECT_EQ(a.x, scenario->recorded_ego()[k].x);
    }
  }
  EXPECT_TRUE(seen);
}

}  // namespace
}  // namespace merge
