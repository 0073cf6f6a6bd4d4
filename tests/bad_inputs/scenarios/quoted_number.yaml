# bad-input corpus (tests/bad_inputs/expected.yaml): a number given as a string
name: bad_inputs_small
description: "the corpus' small dataset: two cars on two parallel lanelets, 4 frames"
dataset_dir: ../datasets/small
recording_id: "1"
ego_track_id: 0
start_frame: 0
duration_s: 0.12
target_lanelet_id: 11
