# Tree reuse across planning steps (issue 17): TAPIR maps the real observation onto the nearest
# observation edge of the executed action and keeps that subtree as the new root; our default
# (observation.threshold_m: .inf) has one edge per action in the search, so the new root is
# always rebuilt from the belief update's particles. Three variants on the shipped scenarios,
# Table 1 otherwise:
#   pomdp_abt            the default: rebuild the tree at every step
#   pomdp_abt_reuse      threshold 2 m: the observation edge within 2 m is reused, n_ep new
#                        episodes run on top of it (TAPIR's reuse for quality)
#   pomdp_abt_reuse_fast threshold 2 m and solver.episodes_include_reused: the reused subtree's
#                        episodes count towards n_ep, only the missing ones run (reuse for time)
#
#   build/experiments/run_experiment configs/pomdp_abt_reuse.yaml -j 1    # results/pomdp_abt_reuse/
# -j 1: the variants are compared in planning time too. About 3 minutes.
# The same three variants on the suite's dev split: configs/pomdp_abt_reuse_dev.yaml.
name: pomdp_abt_reuse
seed: 1
runs: 30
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
reference: pomdp_abt
scenarios:
  - scenarios/scenario1.yaml
  - scenarios/scenario2.yaml
  - scenarios/scenario3.yaml
planners:
  - name: pomdp_abt
    type: pomdp_abt
  - name: pomdp_abt_reuse
    type: pomdp_abt
    params:
      observation: {threshold_m: 2}
  - name: pomdp_abt_reuse_fast
    type: pomdp_abt
    params:
      observation: {threshold_m: 2}
      solver: {episodes_include_reused: true}
