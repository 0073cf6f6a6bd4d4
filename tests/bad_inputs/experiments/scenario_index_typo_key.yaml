# bad-input corpus (tests/bad_inputs/expected.yaml): a misspelt key of a scenario index entry
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [{index: ../indexes/small_index.csv, were: location == 1}]
planners:
  - {name: human, type: human}
  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.04}
