# bad-input corpus (tests/bad_inputs/expected.yaml): no planners
name: bad_inputs
seed: 3
runs: 1
write_traces: true
scenarios: [../scenarios/small.yaml]
