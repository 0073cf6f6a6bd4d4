# bad-input corpus (tests/bad_inputs/expected.yaml): a scenario index that does not exist
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [{index: ../indexes/no_such_index.csv}]
planners:
  - {name: human, type: human}
  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.04}
