// The observation arrays of the Python environment and planners (simulation/observation_features.h)
// and the stepped simulation they are read from (ClosedLoopSimulation).

#include "simulation/observation_features.h"

#include <cmath>

#include <gtest/gtest.h>

#include "scenarios/scenario.h"
#include "simulation/simulator.h"
#include "tests/common/shipped_scenarios.h"

namespace merge {
namespace {


std::shared_ptr<const LoadedScenario> Scenario(int i) { return testing::LoadShippedScenario(i); }

int Column(const auto& names, const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

TEST(ObservationFeatures, EgoVehiclesAndLanesDescribeTheObservation) {
  const auto scenario = Scenario(1);
  ClosedLoopSimulation simulation(*scenario, SimulationSettings{}, 11);
  ASSERT_TRUE(simulation.AwaitsControl());
  const Observation observation = simulation.Observe();
  ObservationFeatureSettings settings;
  settings.nearest_vehicles = 3;
  settings.lane_samples = 5;
  const ObservationFeatures f = EncodeObservation(observation, settings);
  const auto& ego_names = EgoFeatureNames();
  EXPECT_DOUBLE_EQ(f.ego[Column(ego_names, "v")], observation.ego.state.v);
  EXPECT_DOUBLE_EQ(f.ego[Column(ego_names, "p")], observation.ego.state.p);
  EXPECT_EQ(f.ego[Column(ego_names, "lane")], observation.ego.state.lane);
  EXPECT_EQ(f.ego[Column(ego_names, "target_lane")], scenario->target_lane());
  EXPECT_EQ(f.ego[Column(ego_names, "in_target_lane")], 0.0);
  const Lane& lane = scenario->road().lane(observation.ego.state.lane);
  EXPECT_NEAR(f.ego[Column(ego_names, "dist_to_lane_end")], lane.length() - observation.ego.state.p,
              1e-9);
  // The ego is one lane right of the target lane's centre.
  EXPECT_LT(f.ego[Column(ego_names, "target_offset")], -2.5);

  // The 3 nearest vehicles, nearest first, each at its measured position.
  ASSERT_EQ(f.vehicles.size(), 3u * kVehicleFeatures);
  ASSERT_GE(observation.others.size(), 3u);
  double previous = 0.0;
  for (int row = 0; row < 3; ++row) {
    const double* v = f.vehicles.data() + row * kVehicleFeatures;
    EXPECT_EQ(v[0], 1.0);
    const VehicleMeasurement* m = nullptr;
    for (const VehicleMeasurement& candidate : observation.others) {
      if (candidate.track_id == static_cast<int>(v[1])) m = &candidate;
    }
    ASSERT_NE(m, nullptr);
    const double distance = (m->position - observation.ego.position).norm();
    EXPECT_GE(distance, previous);
    previous = distance;
    for (const VehicleMeasurement& other : observation.others) {
      if (row == 0) {
        EXPECT_GE((other.position - observation.ego.position).norm(), distance - 1e-9);
      }
    }
    const Lane& own = scenario->road().lane(static_cast<int>(v[2]));
    EXPECT_LT((own.ToGlobal(v[3], v[4]) - m->position).norm(), 0.05);
    EXPECT_NEAR(v[9], m->length, 1e-12);
  }

  // The lanes ahead: the ego's lane starts under the ego, points every 10 m.
  ASSERT_EQ(f.lanes.size(), 2u * 5u * kLaneFeatures);
  EXPECT_EQ(f.lanes[0], 1.0);
  EXPECT_NEAR(f.lanes[2], 0.0, 0.1);  // x of the first point in the ego frame
  EXPECT_NEAR(f.lanes[kLaneFeatures + 1], 10.0, 1e-12);
  EXPECT_NEAR(f.lanes[kLaneFeatures + 2], 10.0, 0.1);
  const double* target_first = f.lanes.data() + 5 * kLaneFeatures;
  EXPECT_EQ(target_first[0], 1.0);
  EXPECT_NEAR(target_first[3], -f.ego[Column(ego_names, "target_offset")], 0.1);  // y: to the left
}

TEST(ObservationFeatures, MissingVehiclesAndPointsPastTheLaneEndAreZero) {
  const auto scenario = Scenario(1);
  ClosedLoopSimulation simulation(*scenario, SimulationSettings{}, 11);
  Observation observation = simulation.Observe();
  const std::size_t present = observation.others.size();
  ObservationFeatureSettings settings;
  settings.nearest_vehicles = static_cast<int>(present) + 2;
  settings.lane_samples = 200;
  settings.lane_sample_spacing = 5.0;
  const ObservationFeatures f = EncodeObservation(observation, settings);
  for (std::size_t row = present; row < present + 2; ++row) {
    for (int c = 0; c < kVehicleFeatures; ++c)
      EXPECT_EQ(f.vehicles[row * kVehicleFeatures + c], 0.0);
  }
  const Lane& lane = scenario->road().lane(observation.ego.state.lane);
  const int last_valid = static_cast<int>((lane.length() - observation.ego.state.p) / 5.0);
  EXPECT_EQ(f.lanes[last_valid * kLaneFeatures], 1.0);
  EXPECT_EQ(f.lanes[(last_valid + 1) * kLaneFeatures], 0.0);
  for (double value : f.ego) EXPECT_TRUE(std::isfinite(value));
  settings.lane_sample_spacing = 0.0;
  EXPECT_THROW(EncodeObservation(observation, settings), std::invalid_argument);
}

TEST(ClosedLoopSimulation, SteppedByHandGivesRunClosedLoopsTrace) {
  const auto scenario = Scenario(3);
  SimulationSettings settings;
  settings.traffic.mode = TrafficMode::kReactive;
  settings.traffic_seed = 5;
  const Controller controller = [](const Observation& observation) {
    ControlDecision decision;
    decision.control = {observation.ego.state.v < 20.0 ? 0.5 : -0.5,
                        observation.time > 3.0 ? 0.03 : 0.0};
    return decision;
  };
  const SimulationTrace reference = RunClosedLoop(*scenario, settings, controller, 21);
  ClosedLoopSimulation simulation(*scenario, settings, 21);
  int calls = 0;
  while (!simulation.done()) {
    simulation.AdvanceToNextCall();
    if (simulation.done()) break;
    EXPECT_THROW(simulation.StepFrame(), std::logic_error);  // a call is due
    simulation.Apply(controller(simulation.Observe()));
    EXPECT_THROW(simulation.Apply(ControlDecision{}), std::logic_error);  // once per call
    ++calls;
  }
  const SimulationTrace& trace = simulation.trace();
  EXPECT_EQ(static_cast<int>(trace.plan_calls.size()), calls);
  ASSERT_EQ(trace.ego.size(), reference.ego.size());
  for (std::size_t k = 0; k < trace.ego.size(); ++k) {
    EXPECT_EQ(trace.ego[k].x, reference.ego[k].x);
    EXPECT_EQ(trace.ego[k].v, reference.ego[k].v);
  }
  EXPECT_EQ(trace.termination, reference.termination);
  EXPECT_EQ(trace.collisions.size(), reference.collisions.size());
  EXPECT_THROW(simulation.StepFrame(), std::logic_error);
}

}  // namespace
}  // namespace merge
