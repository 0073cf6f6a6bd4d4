# bad-input corpus (tests/bad_inputs/expected.yaml): idm_mobil params that the field reader accepts and
# the planner's IsValid does not (an infinite desired speed)
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [../scenarios/small.yaml]
planners:
  - {name: human, type: human}
  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.04, params: {v_des_mps: .inf}}
