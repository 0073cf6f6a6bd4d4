# The realism of reactive traffic with each vehicle's fitted IDM alone (no
# residual) on the suite's test split (issue 33): the recorded human as the ego,
# 3 rollouts per scenario, realism.csv/.md from the traces (metrics/realism.h). The five configs of
# this folder make the README's realism table.
name: realism_fitted
seed: 1
runs: 3
control_period_s: 1.0
write_traces: true
realism: true
traffic: {mode: reactive, drivers: fitted}
suite:
  cache: ../../cache/suite
  manifest: ../suite/manifest.txt
scenarios:
  - {index: ../../cache/suite/scenarios/index.csv, where: 'split == "test"'}
planners:
  - {name: human, type: human}
