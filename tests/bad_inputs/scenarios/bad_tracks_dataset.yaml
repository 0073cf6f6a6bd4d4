# bad-input corpus (tests/bad_inputs/expected.yaml): the dataset's tracks.csv holds a NaN position
name: bad_inputs_small
description: "the corpus' small dataset: two cars on two parallel lanelets, 4 frames"
dataset_dir: ../datasets/bad_tracks
recording_id: 1
ego_track_id: 0
start_frame: 0
duration_s: 0.12
target_lanelet_id: 11
