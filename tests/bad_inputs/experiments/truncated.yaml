# bad-input corpus (tests/bad_inputs/expected.yaml): cut off inside a flow mapping
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [../scenarios/small.yaml]
planners:
  - {name: human, type: human}
  - {name: idm_mobil, type: idm_mobil, 