# bad-input corpus (tests/bad_inputs/expected.yaml): mpc params that the field reader accepts and
# the planner's IsValid does not (a knot longer than the horizon)
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [../scenarios/small.yaml]
planners:
  - {name: human, type: human}
  - {name: mpc, type: mpc, control_period_s: 0.04, params: {horizon_s: 2, knot_s: 3}}
