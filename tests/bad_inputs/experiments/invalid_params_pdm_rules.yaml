# bad-input corpus (tests/bad_inputs/expected.yaml): pdm_rules params that the field reader accepts and
# the planner's IsValid does not (a step no shorter than the horizon)
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [../scenarios/small.yaml]
planners:
  - {name: human, type: human}
  - {name: pdm_rules, type: pdm_rules, control_period_s: 0.04, params: {horizon_s: 2, step_s: 3}}
