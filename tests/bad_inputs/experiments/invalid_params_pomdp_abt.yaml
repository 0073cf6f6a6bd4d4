# bad-input corpus (tests/bad_inputs/expected.yaml): pomdp_abt params that the field reader accepts and
# the planner's IsValid does not (an infinite belief-update threshold)
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [../scenarios/small.yaml]
planners:
  - {name: human, type: human}
  - {name: pomdp_abt, type: pomdp_abt, control_period_s: 0.04, params: {observation: {update_threshold_m: .inf}}}
