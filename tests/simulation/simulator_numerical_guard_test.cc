// Numerical guards of the simulator: a controller (planner) returning NaN, +inf or -inf in either
// component of its control, at its first call or a later one, ends the run as planner_error with
// the control never integrated: the ego trace up to that call equals the trace of the same run
// with a finite control, stays finite, and has no sample after the call.
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "scenarios/scenario.h"
#include "simulation/simulator.h"

namespace merge {
namespace {

const std::filesystem::path kSource = MERGE_SOURCE_DIR;

std::shared_ptr<const LoadedScenario> Scenario1() {
  return LoadedScenario::Load(LoadScenario(kSource / "configs" / "scenarios" / "scenario1.yaml"));
}

// A test-only controller: a gentle finite control, except at call `bad_call` (0-based), where
// component `component` ("a" or "dtheta") is `bad`. It reports status ok: the simulator must not
// trust the status alone.
Controller BadAtCall(int bad_call, const std::string& component, double bad, int* calls) {
  return [=](const Observation&) {
    ControlDecision decision;
    decision.control = EgoControl{0.5, 0.01};
    if ((*calls)++ == bad_call) {
      (component == "a" ? decision.control.a : decision.control.dtheta) = bad;
    }
    return decision;
  };
}

bool Finite(const EgoSample& s) {
  return std::isfinite(s.t) && std::isfinite(s.x) && std::isfinite(s.y) &&
         std::isfinite(s.heading) && std::isfinite(s.v) && std::isfinite(s.a) &&
         std::isfinite(s.dtheta) && std::isfinite(s.p) && std::isfinite(s.d) && s.lane >= 0;
}

TEST(NumericalGuardTest, NonFiniteControlIsAPlannerErrorAndNeverIntegrated) {
  const auto scenario = Scenario1();
  SimulationSettings settings;
  settings.control_period = 0.2;
  const int steps_per_call = static_cast<int>(std::lround(0.2 / scenario->frame_period()));
  // The reference: the same controller without a bad value (call index past the end).
  int reference_calls = 0;
  const SimulationTrace reference =
      RunClosedLoop(*scenario, settings, BadAtCall(1 << 30, "a", 0.0, &reference_calls), 7);
  ASSERT_GT(reference.plan_calls.size(), 6u);
  const double inf = std::numeric_limits<double>::infinity();
  for (const std::string component : {"a", "dtheta"}) {
    for (const double bad : {std::numeric_limits<double>::quiet_NaN(), inf, -inf}) {
      for (const int bad_call : {0, 5}) {
        SCOPED_TRACE(component + " = " + std::to_string(bad) + " at call " +
                     std::to_string(bad_call));
        int calls = 0;
        const SimulationTrace trace =
            RunClosedLoop(*scenario, settings, BadAtCall(bad_call, component, bad, &calls), 7);
        EXPECT_EQ(trace.termination, TerminationReason::kPlannerError);
        EXPECT_EQ(std::string(ToString(trace.termination)), "planner_error");
        EXPECT_EQ(trace.error_message, "non-finite control");
        ASSERT_EQ(static_cast<int>(trace.plan_calls.size()), bad_call + 1);
        EXPECT_EQ(trace.plan_calls.back().status, PlanCallStatus::kError);
        EXPECT_EQ(calls, bad_call + 1);  // no call after the bad one
        // The ego stops at the sample of the bad call: nothing after it was integrated.
        ASSERT_EQ(static_cast<int>(trace.ego.size()), bad_call * steps_per_call + 1);
        for (std::size_t k = 0; k < trace.ego.size(); ++k) {
          EXPECT_TRUE(Finite(trace.ego[k])) << "sample " << k;
          EXPECT_EQ(trace.ego[k].x, reference.ego[k].x) << "sample " << k;
          EXPECT_EQ(trace.ego[k].v, reference.ego[k].v) << "sample " << k;
          EXPECT_EQ(trace.ego[k].a, reference.ego[k].a) << "sample " << k;
          EXPECT_EQ(trace.ego[k].dtheta, reference.ego[k].dtheta) << "sample " << k;
        }
        EXPECT_EQ(trace.ego.size(), trace.others.size());
      }
    }
  }
}

// A controller that itself reports an error (e.g. a planner that threw) ends the run the same way,
// keeping its message, even when the control it returns is finite.
TEST(NumericalGuardTest, ReportedErrorEndsTheRunWithItsMessage) {
  const auto scenario = Scenario1();
  SimulationSettings settings;
  int calls = 0;
  const Controller controller = [&calls](const Observation&) {
    ControlDecision decision;
    decision.control = EgoControl{1.0, 0.0};
    if (++calls == 3) {
      decision.record.status = PlanCallStatus::kError;
      decision.record.message = "planner threw: out of memory";
    }
    return decision;
  };
  const SimulationTrace trace = RunClosedLoop(*scenario, settings, controller, 1);
  EXPECT_EQ(trace.termination, TerminationReason::kPlannerError);
  EXPECT_EQ(trace.error_message, "planner threw: out of memory");
  EXPECT_EQ(calls, 3);
  for (const EgoSample& sample : trace.ego) EXPECT_TRUE(Finite(sample));
}

}  // namespace
}  // namespace merge
