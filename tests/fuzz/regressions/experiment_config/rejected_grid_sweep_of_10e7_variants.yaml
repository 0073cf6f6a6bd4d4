name: big
runs: 1
scenarios: [scenarios/scenario1.yaml]
planners:
  - {name: idm_mobil, type: idm_mobil}
sweep:
  mode: grid
  include_base: false
  parameters:
    - {setting: control_period_s, values: [0.1,0.11,0.12000000000000001,0.13,0.14,0.15000000000000002,0.16,0.17,0.18,0.19]}
    - {setting: sensing_range_m, values: [0.1,0.11,0.12000000000000001,0.13,0.14,0.15000000000000002,0.16,0.17,0.18,0.19]}
    - {setting: observation_noise.position_variance, values: [0.1,0.11,0.12000000000000001,0.13,0.14,0.15000000000000002,0.16,0.17,0.18,0.19]}
    - {setting: observation_noise.velocity_variance, values: [0.1,0.11,0.12000000000000001,0.13,0.14,0.15000000000000002,0.16,0.17,0.18,0.19]}
    - {setting: observation_noise.heading_variance, values: [0.1,0.11,0.12000000000000001,0.13,0.14,0.15000000000000002,0.16,0.17,0.18,0.19]}
    - {setting: vehicle_limits.a_max_mps2, values: [0.1,0.11,0.12000000000000001,0.13,0.14,0.15000000000000002,0.16,0.17,0.18,0.19]}
    - {setting: budget_ms, values: [0.1,0.11,0.12000000000000001,0.13,0.14,0.15000000000000002,0.16,0.17,0.18,0.19]}
