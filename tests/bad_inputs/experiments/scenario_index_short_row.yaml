# bad-input corpus (tests/bad_inputs/expected.yaml): a scenario index with a row short of a field
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [{index: ../indexes/short_row.csv}]
planners:
  - {name: human, type: human}
  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.04}
