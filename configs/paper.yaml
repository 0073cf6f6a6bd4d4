# The paper experiment (Kollarcik & Hanzalek, POMDP-based trajectory planning for on-ramp highway
# merging): every planner on the three shipped scenarios, 30 seeded runs each.
name: paper
seed: 1
runs: 30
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
write_traces: true
scenarios:
  - scenarios/scenario1.yaml
  - scenarios/scenario2.yaml
  - scenarios/scenario3.yaml
tables:                        # paper tables (make_tables; experiments/paper_tables.h)
  columns: [success, at_fault, merge_time, min_ttc, plan_p95]
  ci: true
  labels:
    scenario1_early_merge: S1 early merge
    scenario2_dense_merge: S2 dense merge
    scenario3_let_pass: S3 let pass
planners:
  - name: human                # the recorded merging vehicle, replayed (the paper's cyan box)
    label: Human
    type: human
  - name: idm_mobil
    label: IDM/MOBIL
    type: idm_mobil
    control_period_s: 0.1      # reactive rules plan at 10 Hz
  - name: pdm_rules            # PDM-Closed-style rules: merge-policy proposals scored by rollout
    label: PDM rules
    type: pdm_rules
    control_period_s: 0.2      # 5 Hz, at most 10 ms per call
  - name: pomdp_abt            # the paper's planner, Table 1 parameters (planners/pomdp_abt)
    label: POMDP-ABT
    type: pomdp_abt
  - name: mpc                  # receding-horizon MPC via Ceres, cost mirroring the reward
    label: MPC
    type: mpc
    control_period_s: 0.5      # its knot spacing
  - name: ompl_sst             # OMPL SST kinodynamic space-time search
    label: OMPL SST
    type: ompl_sst
