# bad-input corpus (tests/bad_inputs/expected.yaml): two planners of one name
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [../scenarios/small.yaml]
planners:
  - {name: human, type: human}
  - {name: human, type: idm_mobil, control_period_s: 0.04}
