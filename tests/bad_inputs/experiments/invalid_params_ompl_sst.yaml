# bad-input corpus (tests/bad_inputs/expected.yaml): ompl_sst params that the field reader accepts and
# the planner's IsValid does not (a shortest plan no shorter than the horizon)
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [../scenarios/small.yaml]
planners:
  - {name: human, type: human}
  - {name: ompl_sst, type: ompl_sst, control_period_s: 0.04, params: {horizon_s: 2, min_plan_duration_s: 3}}
