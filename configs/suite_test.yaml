# The scenario suite's test split (scenarios/suite/suite.h): every planner on every merge of the
# four test locations (L15-L18), never used to tune any planner: report these numbers.
# The suite's files are generated into ../cache/suite on first use (about half a minute) and
# checked against the committed manifest. Settings as in paper.yaml (Table 1), 3 runs.
name: suite_test
seed: 1
runs: 3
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
suite:
  cache: ../cache/suite
  manifest: suite/manifest.txt
scenarios:
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "test"'}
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
  - name: pomdp_abt_congestion   # issue 22's additions for congestion (configs/suite_congested.yaml)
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
