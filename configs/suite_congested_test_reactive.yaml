# The suite's congested regime on the test split (issue 22; for reporting, nothing was tuned
# on it): 36 stop-and-go merges, 1 run each, every planner with its defaults, reactive traffic.
# suite_congested_test_replay.yaml is the same with replayed traffic
# (reactive: every other vehicle by IDM/MOBIL from its recorded state, followers yielding to a
# signalling merger, models/yielding.h).
#   ./build/experiments/run_experiment configs/suite_congested_test_reactive.yaml
name: suite_congested_test_reactive
seed: 1
runs: 1
control_period_s: 1.0
sensing_range_m: 200
v_des_mps: 27.8
observation_noise:
  position_variance: 0.01
  velocity_variance: 0.01
  heading_variance: 0.0
vehicle_limits:
  a_min_mps2: -4.0
  a_max_mps2: 2.0
  dtheta_max_deg: 5.0
write_traces: false              # a suite's traces are gigabytes; rerun a scenario with traces to look at it
traffic: {mode: reactive}
suite:
  cache: ../cache/suite
  manifest: suite/manifest.txt
scenarios:
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "test" and regime == "congested"'}
tables:
  columns: [success, at_fault, not_merged, merge_time, min_ttc, plan_p95]
  ci: true
planners:
  - name: human                  # the recorded merging vehicle, replayed
    label: Human
    type: human
  - name: idm_mobil
    label: IDM/MOBIL
    type: idm_mobil
    control_period_s: 0.1
  - name: pdm_rules            # PDM-Closed-style rules: merge-policy proposals scored by rollout
    label: PDM rules
    type: pdm_rules
    control_period_s: 0.2      # 5 Hz, at most 10 ms per call
  - name: pomdp_abt
    label: POMDP-ABT
    type: pomdp_abt
  - name: pomdp_abt_congestion   # issue 22's model for congestion: all three additions below
    label: POMDP-ABT (congestion)
    type: pomdp_abt
    params:
      actions: {dtheta_reference_speed_mps: 20, brake_for_leader: true}
      yielding: {enabled: true}
  - name: mpc
    label: MPC
    type: mpc
    control_period_s: 0.5
  - name: ompl_sst
    label: OMPL SST
    type: ompl_sst
