# The shipped scenario 2 before issue 20, kept as an extra scenario (not in configs/paper.yaml):
# recording 94 as the generator wrote it then, frozen in data/exid_synthetic_open_gap (its maps/
# links to data/exid_synthetic/maps). Its human waited 5 s before looking for a gap and so let the
# gap it finally took (open from the first second) go by; every planner merges 2-5 s before it.
# The regenerated scenario2.yaml poses the paper's problem instead: no gap fits for 5 s.
# Generator summary then, and what mine_merges found:
# attempt 0, 39 tracks, merger track 18 at 22.1 m/s; lane change starts 5.0 s after start_frame
# (duration 5.0 s), crosses into the target lane at 7.6 s (station 523 m); gaps at lane-change
# start: front 23.9 m (leader 23.7 m/s), rear 63.8 m (follower 24.3 m/s); 6 target-lane vehicles
# within 150 m at start; min box separation 0.76 m simulated, 0.92 m written
# Mined by mine_merges (scenarios/mining/merge_miner.h) from recording 94 (location 7).
# Human (car, track 18) at 22.1 m/s at the start, lane change after 7.6 s into lanelet 1021;
# gaps there: front 26.6 m (1.2 s), rear 58.2 m (2.4 s); 6 target-lane vehicles within 150 m at the start,
# target lane 17.1 veh/km at 23.7 m/s; acceleration lane 258 m, 83 m of it left at the lane change.
name: "scenario2_open_gap"
description: "synthetic (before issue 20); merging vehicle at ~22 m/s, dense target lane whose gap alongside is open from the start; the human merges after ~8 s"
dataset_dir: "../../data/exid_synthetic_open_gap"
recording_id: 94
ego_track_id: 18
start_frame: 425
duration_s: 20
target_lanelet_id: 1021
