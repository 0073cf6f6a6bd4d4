# Ablation of the POMDP planner's reward weights (Kollarcik & Hanzalek, Table 1): each weight one
# decade down and one decade up from the paper's value, one at a time, on the three shipped
# scenarios with the paper's settings. Variants are named pomdp_abt[reward.R_acc=10] etc.;
# compare.md gives each variant's paired difference to the unmodified pomdp_abt (reference).
#
#   build/experiments/run_experiment configs/ablation_reward.yaml            # results/ablation_reward/
#   experiments/slurm/submit.sh configs/ablation_reward.yaml --out results/ablation_reward --shards 16
#
# 13 pomdp_abt variants x 3 scenarios x 30 runs (plus the human reference rows): about 4 minutes
# on 2 cores; use --runs to try it smaller first.
name: ablation_reward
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
reference: pomdp_abt
scenarios:
  - scenarios/scenario1.yaml
  - scenarios/scenario2.yaml
  - scenarios/scenario3.yaml
planners:
  - name: human                # the recorded merging vehicle, replayed (the paper's cyan box)
    type: human
  - name: pomdp_abt            # params default to Table 1 (planners/pomdp_abt/pomdp_abt_params.h)
    type: pomdp_abt
sweep:
  mode: one_at_a_time
  include_base: true
  parameters:
    # Table 1: R_crash 1e6, R_acc 100, R_steer 10 (180/pi)^2 = 32828.06 per rad^2 (the planner
    # takes it per deg^2: R_steer_per_deg2 10), R_vel 100, R_end 10000, R_center 500.
    - {planner: pomdp_abt, param: reward.R_crash, values: [1.0e+5, 1.0e+7]}
    - {planner: pomdp_abt, param: reward.R_acc, values: [10, 1000]}
    - {planner: pomdp_abt, param: reward.R_steer_per_deg2, values: [1, 100]}
    - {planner: pomdp_abt, param: reward.R_vel, values: [10, 1000]}
    - {planner: pomdp_abt, param: reward.R_end, values: [1000, 100000]}
    - {planner: pomdp_abt, param: reward.R_center, values: [50, 5000]}
