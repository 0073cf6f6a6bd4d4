# Real time (issue 17): every planner at planning budgets of 5 ms to 1 s on the scenario suite's
# dev split, the anytime curve of success, merge time and min TTC against the budget.
#
#   build/experiments/run_experiment configs/realtime.yaml             # results/realtime/
#   /usr/bin/python3 scripts/realtime_curves.py results/realtime       # figures and tables
#
# Scenarios: 24 of the dev split's 176, three per regime (free, dense, trucks, congested) at
# each of locations L13 and L14 (the first three in index order). One run per budget; 7 minutes
# on 2 cores (pomdp_abt alone spends 1.9 s of planning per simulated second summed over the
# budgets). For all 176 dev scenarios, replace the eight entries with
#   - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev"'}
# (about 7 times as long).
#
# Budget: `budget_ms` is each call's wall-clock budget (Planner::Plan holds the call to it from
# its start, belief update and preprocessing included; a longer call is a deadline miss).
# pomdp_abt runs without its episode limit here (solver.episodes: 0), so the budget alone ends
# its search; mpc caps its solves at 70 % of the budget, ompl_sst searches for half of it;
# idm_mobil and pdm_rules take no budget (their curves are flat: they finish in 1-5 ms).
# The simulator waits for the planner (the control is applied at the call's time), so a budget
# longer than the control period is allowed and changes no timing of the world.
name: realtime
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
write_traces: true               # per-call times for scripts/realtime_curves.py (24 scenarios: small)
suite:
  cache: ../cache/suite
  manifest: suite/manifest.txt
scenarios:
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev" and regime == "free" and location == 13', limit: 3}
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev" and regime == "free" and location == 14', limit: 3}
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev" and regime == "dense" and location == 13', limit: 3}
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev" and regime == "dense" and location == 14', limit: 3}
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev" and regime == "trucks" and location == 13', limit: 3}
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev" and regime == "trucks" and location == 14', limit: 3}
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev" and regime == "congested" and location == 13', limit: 3}
  - {index: ../cache/suite/scenarios/index.csv, where: 'split == "dev" and regime == "congested" and location == 14', limit: 3}
tables:
  columns: [success, at_fault, not_merged, merge_time, min_ttc, plan_p95]
  ci: true
planners:
  - name: idm_mobil
    label: IDM/MOBIL
    type: idm_mobil
    control_period_s: 0.1
  - name: pdm_rules
    label: PDM rules
    type: pdm_rules
    control_period_s: 0.2
  - name: pomdp_abt
    label: POMDP-ABT
    type: pomdp_abt
    params:
      solver: {episodes: 0}    # anytime: the budget ends the search
  - name: mpc
    label: MPC
    type: mpc
    control_period_s: 0.5
  - name: ompl_sst
    label: OMPL SST
    type: ompl_sst
sweep:
  mode: grid
  include_base: false
  parameters:
    - {setting: budget_ms, values: [5, 10, 20, 50, 100, 200, 500, 1000]}
