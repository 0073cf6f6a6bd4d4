# The suite's congested regime on the dev split (issue 22) with reactive traffic: every other
# vehicle driven by IDM/MOBIL from its recorded state, followers yielding to a signalling merger
# (models/yielding.h). Replace the traffic line by
#   traffic: {mode: reactive, yielding: false}
# for the same traffic without yielding.
#
#   build/experiments/run_experiment configs/suite_congested_reactive.yaml   # about 3 minutes
name: suite_congested_reactive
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
traffic: {mode: reactive}
write_traces: false              # a suite's traces are gigabytes; rerun a scenario with traces to look at it
suite:
  cache: ../cache/suite
  manifest: suite/manifest.txt
scenarios:
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev" and regime == "congested"'}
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
  - name: pomdp_abt_paper_dtheta       # Table 1's heading offsets at every speed
    type: pomdp_abt
    params:
      actions: {dtheta_reference_speed_mps: 0}
  - name: pomdp_abt_dtheta_ref_20      # offsets scaled below 20 m/s instead of 12.5 m/s
    type: pomdp_abt
    params:
      actions: {dtheta_reference_speed_mps: 20}
  - name: pomdp_abt_brake_for_leader   # the brake action also for a leader it closes in on
    type: pomdp_abt
    params:
      actions: {brake_for_leader: true}
  - name: pomdp_abt_yielding           # the model's followers yield to a signalling ego
    type: pomdp_abt
    params:
      yielding: {enabled: true}
