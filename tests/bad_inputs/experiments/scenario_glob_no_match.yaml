# bad-input corpus (tests/bad_inputs/expected.yaml): a scenario glob that matches no file
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [../scenarios/no_such_*.yaml]
planners:
  - {name: human, type: human}
  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.04}
