# The suite's sanity check: the recorded human of every scenario of the suite (both splits),
# replayed. It must succeed in at least 99 % of the scenarios with no at-fault collision;
# otherwise the miner or the generated data is wrong (tests/experiments/suite_sanity_test.cc).
# Replay is deterministic: one run per scenario.
name: suite_human
seed: 1
runs: 1
control_period_s: 1.0
sensing_range_m: 200
v_des_mps: 27.8
write_traces: false
suite:
  cache: ../cache/suite
  manifest: suite/manifest.txt
scenarios:
  - {index: ../cache/suite/scenarios/index.csv}
planners:
  - name: human
    label: Human
    type: human
