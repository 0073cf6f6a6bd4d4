# bad-input corpus (tests/bad_inputs/expected.yaml): a negative count
name: bad_inputs
seed: 3
runs: -3
write_traces: true
scenarios: [../scenarios/small.yaml]
planners:
  - {name: human, type: human}
  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.04}
