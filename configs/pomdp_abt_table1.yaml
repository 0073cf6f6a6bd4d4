# The paper experiment for the POMDP-ABT planner alone, with every planner parameter written out:
# the values of the paper's Table 1 (Kollarcik & Hanzalek, POMDP-based trajectory planning for
# on-ramp highway merging) and, marked "ours", the settings the paper does not give
# (planners/pomdp_abt/pomdp_abt_params.h and merging_model.h give the reasons). These are also
# the built-in defaults, so `params` may be left out; copy this block to vary one coefficient.
#   build/experiments/run_experiment configs/pomdp_abt_table1.yaml -j 1
name: pomdp_abt_table1
seed: 1
runs: 30
control_period_s: 1.0          # Table 1: time step 1 s
sensing_range_m: 200
v_des_mps: 27.8
observation_noise:             # Table 1: R = diag(0.01, 0.01, 0)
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
planners:
  - name: pomdp_abt
    type: pomdp_abt
    params:
      solver:
        episodes: 10000            # n_ep
        time_budget_ms: 0          # 0: episodes only (set > 0 for the time-budget mode)
        depth: 10                  # N
        particles: 1000            # n_par
        ucb_c: 200000              # c
        discount: 1                # gamma
        episode_end: after_new_action   # TAPIR's UCB search
        replenish_attempts_per_particle: 2   # ours: rejection-sampling attempts per particle
        threads: 1                 # ours: 1 tree; T > 1 = root-parallel, T trees of n_ep / T
        episodes_include_reused: false   # ours: with a reused subtree run only the missing episodes
      observation:
        threshold_m: .inf          # ours: one observation edge per action in the search
        velocity_weight_s: 1       # ours: distance = max_i |dpos_i| + 1 s |dvel_i|
        update_threshold_m: 2      # ours: belief update acceptance radius
      actions:                     # Table 1: 5 x 7 actions
        a_mps2: [-1, -0.5, 0, 0.5, 1]
        dtheta_deg: [-2, -1, -0.5, 0, 0.5, 1, 2]
        keep_target_lane: true     # ours: no lane change out of the target lane once in it
        keep_stoppable: true       # ours: in a lane that ends, no action after which a stop before its end is impossible
        brake_mps2: -4             # ours: braking actions at -4 m/s^2 (paper: none, 0)
        brake_steers: true         # ours: one brake action per heading offset (false: straight ahead only)
        brake_from_mps2: 2         # ours: legal where a stop before the lane's end needs > 2 m/s^2
        brake_for_leader: false    # ours, off: also legal where closing in on a leader needs > 2 m/s^2
        dtheta_reference_speed_mps: 12.5   # ours: offsets scaled by 12.5 / v below 12.5 m/s (paper: 0)
      reward:
        R_crash: 1000000
        R_acc: 100
        R_steer_per_deg2: 10       # Table 1: 10 (180/pi)^2 per rad^2
        R_vel: 100
        R_center: 500
        R_cst: 1000
        R_end: 10000
        R_dist: 500
        R_h: 100
        v_des_mps: 27.8
        min_time_left_s: 0.1       # ours: floor of t_left in r_change
        crash_substeps: 5          # ours: collision tested 5 times per step (paper: 1)
        collision_margin_m: 0.3    # ours: the ego's rectangle enlarged by 0.3 m (paper: 0)
        lane_end_stop: true        # ours: h counts r_crash when the ego cannot stop before the lane's end
      idm:
        a_max_mps2: 1
        a_min_mps2: -1
        tau_s: 1.5
        delta: 4
        d_min_m: 1
        v_des_mps: 27.8
        clip_desired_gap: false    # the paper's IDM form
        v_des_from_speed: true     # ours: each driver's v_des is its measured speed (paper: 27.8)
        v_des_floor_mps: 1         # ours: ... at least this
      yielding:                    # ours, off: the model's followers yield to a signalling ego
        enabled: false
        probability: 1
        yield_decel_mps2: {mean: 1.5, sd: 0.5, min: 0.5, max: 3}
        yield_range_m: 50
        yield_max_speed_difference_mps: 5
        nose_in_offset_m: 0.3
        nose_in_heading_deg: 0.5
        zipper_zone_m: 50
      Sigma: {v_des_variance: 9, accel_variance: 0.04}     # Table 1: diag(9, 0.04)
      Q: {position_variance: 0, velocity_variance: 0}       # Table 1: 0
      R: {position_variance: 0.01, velocity_variance: 0.01, heading_variance: 0}
      lane_probability: {distance_exponent: 4, heading_gain: 3, min_probability: 0.001}
      belief: {max_vehicles: 10, rebuild_ego_error_m: 3, relevant_lanes_only: true, update_share: 0.25}   # ours
