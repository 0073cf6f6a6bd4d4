// The shared planner conformance suite (issue 3, "Planner API"; after OMPL's
// tests/base/PlannerTest.h): every entry of RegisteredPlanners() -- so every planner added to
// planners/registry.cc later -- is created with its default params, Reset on a hand-made on-ramp
// scenario and called on a few hand-made observations. It must produce finite controls with status
// ok within a generous budget (the control period), repeat its controls exactly after a Reset with
// the same seed, and agree with a second instance Reset with the same seed.

#include <cmath>
#include <memory>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "models/vehicle_models.h"
#include "planners/planner.h"
#include "planners/registry.h"
#include "tests/common/planner_test_params.h"
#include "utilities/yaml_fields.h"
#include "tests/common/on_ramp.h"

namespace merge {

// gtest prints a parameter with this (ADL in merge).
void PrintTo(const PlannerRegistration& registration, std::ostream* out) {
  *out << registration.type;
}

namespace {

using testing::kLaneWidth;
constexpr double kControlPeriod = 1.0;  // [s] the paper's (and the experiment's default) period
constexpr std::uint64_t kSeed = 12345;

// Lane 0: a 300 m merge lane that ends (on-ramp), its left boundary y = 0; lane 1: the target
// lane on its left, x in [-100, 800]. Change 0 -> 1 allowed from p = 40 m on.
Road OnRamp() {
  return testing::OnRamp({.taper_m = 0.0,
                          .sample_step_m = 10.0,
                          .dashed_from_m = testing::kDashedFrom,
                          .target_change_allowed = false,
                          .is_onramp = true});
}

VehicleMeasurement Vehicle(int id, double x, double y, double vx) {
  VehicleMeasurement m;
  m.track_id = id;
  m.position = Vec2(x, y);
  m.velocity = Vec2(vx, 0.0);
  m.heading = Vec2(1.0, 0.0);
  m.length = 4.6;
  m.width = 1.9;
  return m;
}

Observation Observe(const Road& road, double t, const EgoState& ego, double dtheta, double a,
                    std::vector<VehicleMeasurement> others) {
  Observation obs;
  obs.time = t;
  obs.ego.state = ego;
  const VehiclePose pose = EgoGlobalPose(road, ego, dtheta);
  obs.ego.position = pose.position;
  obs.ego.heading = pose.heading;
  obs.ego.dtheta = dtheta;
  obs.ego.a = a;
  obs.others = std::move(others);
  obs.road = &road;
  obs.target_lane = 1;
  obs.control_period = kControlPeriod;
  return obs;
}

// Hand-made calls of a run (lane 0 p = x, lane 1 p = x + 100):
//   tight  on the merge lane 0.6 m towards the target lane, a slower target-lane vehicle 9 m
//          behind: a change in progress may go on, a new one would not start (for idm_mobil);
//   after  in the target lane behind a leader, a vehicle alongside on the ramp;
//   open   on the merge lane near its end with a wide gap alongside.
// The sequence ends in `tight` after `open`, so a planner that keeps state across Reset (e.g. a
// change in progress) plans the first call of a repeated sequence differently.
std::vector<Observation> Sequence(const Road& road) {
  const double y0 = -0.5 * kLaneWidth, y1 = 0.5 * kLaneWidth;
  const auto tight = [&](double t) {
    return Observe(road, t, EgoState{210.0, 0.6, 20.0, 0}, 0.03, 0.0,
                   {Vehicle(1, 210.0 - 9.0 - 4.55, y1, 17.0), Vehicle(2, 260.0, y1 + 0.1, 22.0),
                    Vehicle(3, 240.0, y0, 15.0)});
  };
  std::vector<Observation> sequence;
  sequence.push_back(tight(0.0));
  sequence.push_back(Observe(road, 1.0, EgoState{320.0, -0.4, 24.0, 1}, -0.01, 0.5,
                             {Vehicle(4, 260.0, y1, 26.0), Vehicle(5, 180.0, y1, 25.0),
                              Vehicle(6, 215.0, y0, 20.0)}));
  sequence.push_back(Observe(road, 2.0, EgoState{190.0, 0.0, 20.0, 0}, 0.0, -0.5,
                             {Vehicle(7, 150.0, y1, 20.0), Vehicle(8, 240.0, y1 - 0.2, 22.0)}));
  sequence.push_back(tight(3.0));
  return sequence;
}

ScenarioContext Context(const Road& road) {
  ScenarioContext context;
  context.scenario_name = "conformance_on_ramp";
  context.road = &road;
  context.target_lane = 1;
  context.control_period = kControlPeriod;
  return context;
}

PlanningBudget GenerousBudget() { return PlanningBudget{1000.0 * kControlPeriod}; }

std::vector<EgoControl> PlanSequence(Planner& planner, const std::vector<Observation>& sequence) {
  std::vector<EgoControl> controls;
  for (const Observation& obs : sequence) {
    controls.push_back(planner.Plan(obs, GenerousBudget()).control);
  }
  return controls;
}

void ExpectSameControls(const std::vector<EgoControl>& a, const std::vector<EgoControl>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].a, b[i].a) << "call " << i;
    EXPECT_EQ(a[i].dtheta, b[i].dtheta) << "call " << i;
  }
}

class PlannerConformanceTest : public ::testing::TestWithParam<PlannerRegistration> {
 protected:
  std::unique_ptr<Planner> Create() const {
    std::unique_ptr<Planner> planner = GetParam().factory(PlannerTestParams(GetParam().type));
    EXPECT_NE(planner, nullptr);
    return planner;
  }
  const Road road_ = OnRamp();
  const std::vector<Observation> sequence_ = Sequence(road_);
};

TEST_P(PlannerConformanceTest, CreatesWithDefaultParamsUnderItsRegistryName) {
  const std::unique_ptr<Planner> planner = Create();
  ASSERT_NE(planner, nullptr);
  EXPECT_EQ(planner->type(), GetParam().type);
  EXPECT_FALSE(GetParam().description.empty());
  // The same through the registry's entry point.
  EXPECT_EQ(CreatePlanner(GetParam().type, PlannerTestParams(GetParam().type))->type(),
            GetParam().type);
  // Every type but python has a default for every param; python needs its class.
  if (GetParam().type == "python") {
    EXPECT_THROW(CreatePlanner(GetParam().type, yaml::RawNode{}), yaml::YamlError);
  } else {
    EXPECT_EQ(CreatePlanner(GetParam().type, yaml::RawNode{})->type(), GetParam().type);
  }
}

TEST_P(PlannerConformanceTest, PlansFiniteControlsWithStatusOkWithinAGenerousBudget) {
  const std::unique_ptr<Planner> planner = Create();
  ASSERT_NE(planner, nullptr);
  planner->Reset(kSeed, Context(road_));
  for (std::size_t i = 0; i < sequence_.size(); ++i) {
    const PlanResult result = planner->Plan(sequence_[i], GenerousBudget());
    SCOPED_TRACE(::testing::Message() << "call " << i << ": " << result.message);
    EXPECT_EQ(result.status, PlanStatus::kOk) << ToString(result.status);
    EXPECT_NE(result.status, PlanStatus::kTimeout);
    EXPECT_TRUE(std::isfinite(result.control.a));
    EXPECT_TRUE(std::isfinite(result.control.dtheta));
    EXPECT_GE(result.elapsed_ms, 0.0);
    EXPECT_LE(result.elapsed_ms, GenerousBudget().time_ms);
    for (const PlannedPoint& point : result.predicted_trajectory) {
      EXPECT_TRUE(std::isfinite(point.t) && std::isfinite(point.x) && std::isfinite(point.y) &&
                  std::isfinite(point.v));
    }
  }
}

TEST_P(PlannerConformanceTest, ResetWithTheSameSeedRepeatsTheControls) {
  const std::unique_ptr<Planner> planner = Create();
  ASSERT_NE(planner, nullptr);
  planner->Reset(kSeed, Context(road_));
  const std::vector<EgoControl> first = PlanSequence(*planner, sequence_);
  planner->Reset(kSeed, Context(road_));
  const std::vector<EgoControl> second = PlanSequence(*planner, sequence_);
  ExpectSameControls(first, second);
}

TEST_P(PlannerConformanceTest, TwoInstancesWithTheSameSeedGiveTheSameControls) {
  const std::unique_ptr<Planner> a = Create();
  const std::unique_ptr<Planner> b = Create();
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  // b first plans the last calls with another seed: Reset must clear what that left behind.
  b->Reset(kSeed + 1, Context(road_));
  PlanSequence(*b, {sequence_.begin() + 2, sequence_.end()});
  a->Reset(kSeed, Context(road_));
  b->Reset(kSeed, Context(road_));
  ExpectSameControls(PlanSequence(*a, sequence_), PlanSequence(*b, sequence_));
}

// Every stat key a planner reports is one it declares (Planner::StatKeys), each declared once:
// the tables, the plan traces and the tests read stats by these names.
TEST_P(PlannerConformanceTest, ReportsOnlyTheStatKeysItDeclares) {
  const std::unique_ptr<Planner> planner = Create();
  ASSERT_NE(planner, nullptr);
  const std::vector<std::string> declared = planner->StatKeys();
  const std::set<std::string> unique(declared.begin(), declared.end());
  EXPECT_EQ(unique.size(), declared.size()) << "a stat key is declared twice";
  for (const std::string& key : declared) EXPECT_FALSE(key.empty());
  planner->Reset(kSeed, Context(road_));
  std::set<std::string> reported;
  for (const Observation& observation : sequence_) {
    for (const auto& [key, value] : planner->Plan(observation, GenerousBudget()).stats) {
      reported.insert(key);
    }
  }
  for (const std::string& key : reported) {
    EXPECT_TRUE(planner->DeclaresStat(key))
        << GetParam().type << " reports the stat '" << key << "' but does not declare it";
  }
  EXPECT_FALSE(planner->DeclaresStat("no_such_stat_key") && !unique.count("*"));
}

INSTANTIATE_TEST_SUITE_P(Registry, PlannerConformanceTest,
                         ::testing::ValuesIn(RegisteredPlanners()),
                         [](const ::testing::TestParamInfo<PlannerRegistration>& info) {
                           return info.param.type;
                         });

TEST(PlannerRegistryTest, HasPlannersWithUniqueNames) {
  const std::vector<PlannerRegistration>& planners = RegisteredPlanners();
  ASSERT_FALSE(planners.empty());
  for (std::size_t i = 0; i < planners.size(); ++i) {
    for (std::size_t j = i + 1; j < planners.size(); ++j) {
      EXPECT_NE(planners[i].type, planners[j].type);
    }
  }
}

}  // namespace
}  // namespace merge
