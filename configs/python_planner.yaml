# A planner written in Python (issue 21) beside the paper's planner and a rule baseline, on the
# paper's scenarios with the paper's settings:
#   ./build/experiments/run_experiment configs/python_planner.yaml -j 1
# (-j 1: Python planners share one interpreter; with --isolate each run has its own process.)
name: python_planner
seed: 1
runs: 10
control_period_s: 1.0
sensing_range_m: 200
v_des_mps: 27.8
observation_noise: {position_variance: 0.01, velocity_variance: 0.01, heading_variance: 0.0}
vehicle_limits: {a_min_mps2: -4.0, a_max_mps2: 2.0, dtheta_max_deg: 5.0}
write_traces: true
scenarios:
  - scenarios/scenario1.yaml
  - scenarios/scenario2.yaml
  - scenarios/scenario3.yaml
planners:
  - name: human
    type: human
  - name: random_shooting          # examples/python/random_shooting.py
    label: Random shooting (Python)
    type: python
    params:
      module: random_shooting:RandomShootingPlanner
      python_path: [../examples/python]
      params: {samples: 64, horizon: 5}
  - name: idm_mobil
    type: idm_mobil
    control_period_s: 0.1
  - name: pomdp_abt
    type: pomdp_abt
