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
planners:
  - {name: idm_mobil, type: idm_mobil}
