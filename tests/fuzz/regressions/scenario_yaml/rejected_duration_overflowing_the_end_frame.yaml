name: "scenario1_early_merge"
description: "synthetic; merging vehicle at ~18 m/s, three vehicles in the target lane, the human changes lane early (within ~4 s)"
dataset_dir: "../../data/exid_synthetic"
recording_id: 93
ego_track_id: 7
start_frame: 426
duration_s: 444444420
target_lanelet_id: 1015
