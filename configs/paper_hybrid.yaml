# The paper experiment (configs/paper.yaml) with hybrid traffic (issue 9): every other vehicle
# replays its recorded track until the ego comes within interaction_distance_m of it in its lane or
# a neighbour lane (or becomes its leader), then IDM / MOBIL drive it from its state at that moment
# (simulation/traffic_model.h). An ego within cascade_deviation_m of where the recording has the
# vehicle it replaced triggers nothing (issue 33): the replayed human sees the replay.
name: paper_hybrid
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
traffic:                       # TrafficSettings (simulation/traffic_model.h); unlisted keys keep defaults
  mode: hybrid
  interaction_distance_m: 50   # hybrid: switch to the model when the ego is this close
  # drivers: calibrated (the default): each vehicle's IDM, reaction delay and lane changes are
  # fitted to its own recording (simulation/driver_calibration.h); the distributions below give
  # its politeness and the duration of a change MOBIL starts, and the whole driver of a vehicle
  # without a usable fit (drivers: drawn uses them for every vehicle). Drawn from each run's
  # traffic seed (TrafficSeed(seed, scenario, run)):
  desired_speed_factor: {mean: 1.0, sd: 0.05, min: 0.85, max: 1.2}  # x recorded mean speed
  time_headway_s: {mean: 1.2, sd: 0.3, min: 0.6, max: 2.2}
  politeness: {mean: 0.3, sd: 0.15, min: 0.0, max: 1.0}
  lane_change_duration_s: {mean: 4.5, sd: 0.75, min: 3.0, max: 6.5}
scenarios:
  - scenarios/scenario1.yaml
  - scenarios/scenario2.yaml
  - scenarios/scenario3.yaml
planners:                      # the planner list of configs/paper.yaml
  - name: human                # the recorded merging vehicle, replayed (the paper's cyan box)
    type: human
  - name: idm_mobil
    type: idm_mobil
    control_period_s: 0.1      # reactive rules plan at 10 Hz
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
