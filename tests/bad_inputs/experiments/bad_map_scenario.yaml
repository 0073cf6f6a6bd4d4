# bad-input corpus (tests/bad_inputs/expected.yaml): the scenario's map has no lanelets (found when the runner loads it)
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [../scenarios/bad_map_dataset.yaml]
planners:
  - {name: human, type: human}
  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.04}
