# What each of the POMDP planner's additions to the paper does (planners/pomdp_abt/pomdp_abt_params.h
# gives the reasons): the default planner, the paper-literal planner with every addition off,
# each addition switched off alone, and observation branching in the search (TAPIR's mapping of
# observations onto tree edges within a radius, with subtree reuse), on the three shipped
# scenarios with the paper's settings.
# compare.md gives each variant's paired difference to the default pomdp_abt (reference).
#
#   build/experiments/run_experiment configs/pomdp_abt_additions.yaml      # results/pomdp_abt_additions/
#
# 9 variants x 3 scenarios x 30 runs: about 3 minutes on 2 cores.
name: pomdp_abt_additions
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
write_traces: false
reference: pomdp_abt
scenarios:
  - scenarios/scenario1.yaml
  - scenarios/scenario2.yaml
  - scenarios/scenario3.yaml
planners:
  - name: pomdp_abt            # the defaults: Table 1 plus the additions
    type: pomdp_abt
  - name: pomdp_abt_paper_literal   # every addition off: the paper's model as written
    type: pomdp_abt
    params:
      actions: {keep_target_lane: false, brake_mps2: 0}
      reward: {crash_substeps: 1, collision_margin_m: 0, lane_end_stop: false}
      idm: {v_des_from_speed: false}
  - name: pomdp_abt_any_lane   # actions may leave the target lane again (the paper's action set)
    type: pomdp_abt
    params:
      actions: {keep_target_lane: false}
  - name: pomdp_abt_crash_at_step_ends   # collision tested once per 1 s step (the paper's test)
    type: pomdp_abt
    params:
      reward: {crash_substeps: 1}
  - name: pomdp_abt_no_margin  # the ego's exact rectangle in r_crash
    type: pomdp_abt
    params:
      reward: {collision_margin_m: 0}
  - name: pomdp_abt_idm_v_des_27_8   # every other driver's IDM v_des is Table 1's 27.8 m/s
    type: pomdp_abt
    params:
      idm: {v_des_from_speed: false}
  - name: pomdp_abt_no_brake_action   # the paper's 35 actions: braking at most -1 m/s^2
    type: pomdp_abt
    params:
      actions: {brake_mps2: 0}
  - name: pomdp_abt_no_lane_end_stop   # the paper's heuristic: no look-ahead to the lane's end
    type: pomdp_abt
    params:
      reward: {lane_end_stop: false}
  - name: pomdp_abt_observation_branching   # search tree branches on observations within 2 m
    type: pomdp_abt
    params:
      observation: {threshold_m: 2}
