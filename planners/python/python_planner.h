#pragma once
// The "python" planner type (issue 21): a planner written in Python, run by run_experiment with
// the same seeds, metrics, tables, traces, timing and --isolate as any other.
//
//   planners:
//     - name: random_shooting
//       type: python
//       params:
//         module: random_shooting:RandomShootingPlanner   # "module.path:ClassName"
//         python_path: [../examples/python]   # folders put on sys.path (relative to the config)
//         params: {samples: 32}               # passed to the class's constructor as a dict
//         observation: {nearest_vehicles: 8, lane_samples: 10, lane_sample_spacing_m: 10}
//
// The class follows merge_bench.Planner (python/merge_bench/planner.py): constructed as
// Class(params) once per run, then reset(seed, context) and plan(observation, budget) ->
// (a, dtheta) or (a, dtheta, stats). `observation` holds the arrays of the Python environment
// (simulation/observation_features.h) and `time`; `budget` has time_ms and deadline
// (time.monotonic() seconds). An exception in Python, or a return that is not two finite
// numbers, makes the call a planner error (the run's row says planner_error and the message).
//
// All Python planners of a process share one interpreter and its GIL: with run_experiment -j 2
// two Python runs wait for each other, and the wait counts in the planning time (reported as the
// stat gil_wait_ms). Time Python planners with -j 1, or with --isolate (a process per run).

#include <memory>

#include "planners/planner.h"
#include "utilities/yaml_fields.h"

namespace merge {

/// Registry factory: imports the module and checks the class (a YamlError at params.module if
/// either fails, with Python's message).
std::unique_ptr<Planner> MakePythonPlanner(const yaml::RawNode& params);

}  // namespace merge
