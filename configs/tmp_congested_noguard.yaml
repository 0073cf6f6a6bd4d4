# The scenario suite's dev split (scenarios/suite/suite.h): every planner on every merge of the
# four dev locations (L11-L14). Tune planners here, nowhere else.
# The suite's files are generated into ../cache/suite on first use (about half a minute) and
# checked against the committed manifest. Settings as in paper.yaml (Table 1), 3 runs.
name: congested_dev_noguard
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
write_traces: false
lane_end_guard: false
suite:
  cache: ../cache/suite
  manifest: suite/manifest.txt
scenarios:
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev" and regime == "congested"'}
tables:
  columns: [success, at_fault, not_merged, merge_time, min_ttc, plan_p95]
  ci: true
planners:
  - name: idm_mobil
    label: IDM/MOBIL
    type: idm_mobil
    control_period_s: 0.1
  - name: pdm_rules
    type: pdm_rules
    control_period_s: 0.2
  - name: pomdp_abt
    label: POMDP-ABT
    type: pomdp_abt
  - name: mpc
    label: MPC
    type: mpc
    control_period_s: 0.5
  - name: ompl_sst
    label: OMPL SST
    type: ompl_sst
  - name: pomdp_abt_before_issue22
    type: pomdp_abt
    params:
      actions: {brake_mps2: 0}
      reward: {lane_end_stop: false}
