# The paper's planners on every on-ramp merge that mine_merges found in a dataset:
#   build/scenarios/tools/mine_merges /path/to/exiD --out merges/exid
#   build/experiments/run_experiment configs/exid_merges.yaml
# (with the shipped synthetic data: mine_merges data/exid_synthetic --out merges/exid).
# Settings as in configs/paper.yaml (Table 1); fewer runs per scenario, as there are many.
name: exid_merges
seed: 1
runs: 3
control_period_s: 1.0          # paper Table 1: time step 1 s
sensing_range_m: 200
v_des_mps: 27.8                # paper Table 1
observation_noise:             # paper Table 1: R = diag(0.01, 0.01, 0)
  position_variance: 0.01
  velocity_variance: 0.01
  heading_variance: 0.0
vehicle_limits:
  a_min_mps2: -4.0
  a_max_mps2: 2.0
  dtheta_max_deg: 5.0
write_traces: false            # thousands of scenarios: summary tables only
scenarios:
  - {index: ../merges/exid/index.csv}   # e.g. add  where: "location == 2"
planners:
  - name: human
    type: human
  - name: idm_mobil
    type: idm_mobil
    control_period_s: 0.1
  - name: pdm_rules            # PDM-Closed-style rules: merge-policy proposals scored by rollout
    type: pdm_rules
    control_period_s: 0.2      # 5 Hz, at most 10 ms per call
  - name: pomdp_abt
    type: pomdp_abt
  - name: mpc
    type: mpc
    control_period_s: 0.5
  - name: ompl_sst
    type: ompl_sst
