# The bad-input corpus. Every file listed under a reader's section must be rejected by that reader
# with one error (a single line) of the reader's error type whose message names the file and
# contains every substring in `error`: where in the file (line, element id, column or key) and
# what was expected. The tests also check that each section's valid files load (the cases are
# small departures from them) and that every file of maps/, exid/, scenarios/ and experiments/ is
# listed here.
#   tests/scenarios/bad_input_test.cc    maps, recordings, scenarios
#   tests/experiments/bad_config_test.cc experiments, and run_experiment end to end on a few
# Paths are relative to this folder; `missing: true` marks a file that must not exist; `names`
# is the file the message must name when it is not the case's file (a scenario's bad dataset, a
# bad scenario index). indexes/ holds the scenario indexes (index.csv format) the experiment
# cases select from.

# LoadRoad (lanelet2 reader + road builder) with the small dataset's UTM origin; MapError.
maps:
  valid: [datasets/small/maps/lanelet2/1_small/location1.osm]
  cases:
    - {file: maps/truncated.osm, error: ["truncated.osm:39:", "malformed XML"]}
    - {file: maps/not_osm.osm, error: ["not an OSM file: no <osm> root element"]}
    - {file: maps/no_lanes.osm, error: ["empty map: no lanelets", "9 nodes, 3 ways, 1 other relations"]}
    - {file: maps/way_missing_node.osm, error: ["way_missing_node.osm:45:", "way 2 references missing node 99"]}
    - {file: maps/lanelet_missing_way.osm, error: ["lanelet_missing_way.osm:52:", "lanelet relation 10 references missing way 7 (role right)"]}
    - {file: maps/lanelet_no_right_member.osm, error: ["lanelet_no_right_member.osm:50:", "lanelet relation 10 has 0 members with role 'right', needs exactly one"]}
    - {file: maps/lanelet_two_left_members.osm, error: ["lanelet_two_left_members.osm:60:", "lanelet relation 11 has 2 members with role 'left', needs exactly one"]}
    - {file: maps/lanelet_member_is_node.osm, error: ["lanelet_member_is_node.osm:51:", "lanelet relation 10: the left bound member is a 'node', must be a way"]}
    - {file: maps/lanelet_bad_member_ref.osm, error: ["lanelet_bad_member_ref.osm:51:", "lanelet relation 10: the left bound has an invalid ref 'two'"]}
    - {file: maps/node_nan_lat.osm, error: ["node_nan_lat.osm:15:", "node 5 has a missing or invalid lat 'nan'"]}
    - {file: maps/node_inf_lon.osm, error: ["node_inf_lon.osm:24:", "node 8 has a missing or invalid lon 'inf'"]}
    - {file: maps/node_missing_lon.osm, error: ["node_missing_lon.osm:3:", "node 1 has a missing or invalid lon ''"]}
    - {file: maps/node_lat_out_of_range.osm, error: ["node_lat_out_of_range.osm:3:", "node 1: cannot project lat 95"]}
    - {file: maps/node_bad_id.osm, error: ["node_bad_id.osm:9:", "node has a missing or invalid id '3a' (need a 64-bit integer)"]}
    - {file: maps/duplicate_node_id.osm, error: ["duplicate_node_id.osm:30:", "duplicate node id 3"]}
    - {file: maps/duplicate_lanelet_id.osm, error: ["duplicate_lanelet_id.osm:60:", "duplicate lanelet relation id 10"]}
    - {file: maps/bound_single_point.osm, error: ["bound_single_point.osm:51:", "lanelet relation 10: right bound way 3 has 1 point(s), a bound needs at least two"]}
    - {file: maps/zero_area_lanelet.osm, error: ["zero_area_lanelet.osm:50:", "lanelet relation 10 has zero area"]}
    - {file: maps/bad_speed_limit.osm, error: ["bad_speed_limit.osm:57:", "lanelet relation 10: tag 'speed_limit': speed limit 'fast' is neither 'none' nor a number"]}
    - {file: maps/bad_onramp_flag.osm, error: ["bad_onramp_flag.osm:57:", "lanelet relation 10: tag 'onramp': 'maybe' is not yes or no"]}
    - {file: maps/no_such_map.osm, missing: true, error: ["cannot open map file"]}

# ReadRecording on the small dataset's three files with the case's file in place of the one its
# name prefix says: rm_ recordingMeta, tm_ tracksMeta, tracks_ tracks; RecordingFormatError.
recordings:
  valid: [datasets/small/data]
  cases:
    - {file: exid/rm_missing_frame_rate.csv, error: ["rm_missing_frame_rate.csv:1:", "column 'frameRate': missing column"]}
    - {file: exid/rm_duplicate_column.csv, error: ["rm_duplicate_column.csv:1:", "column 'recordingId': appears twice in the header"]}
    - {file: exid/rm_header_only.csv, error: ["rm_header_only.csv:2:", "expected one data row, got none"]}
    - {file: exid/rm_empty.csv, error: ["rm_empty.csv:", "the file is empty (expected a header line)"]}
    - {file: exid/rm_truncated_row.csv, error: ["rm_truncated_row.csv:2:", "expected 15 comma-separated fields as in the header, got 10"]}
    - {file: exid/rm_nan_frame_rate.csv, error: ["rm_nan_frame_rate.csv:2:", "column 'frameRate': expected a finite number, got 'nan'"]}
    - {file: exid/rm_inf_utm_origin.csv, error: ["rm_inf_utm_origin.csv:2:", "column 'xUtmOrigin': expected a finite number, got 'inf'"]}
    - {file: exid/rm_two_rows.csv, error: ["rm_two_rows.csv:3:", "expected exactly one data row, got a second one"]}
    - {file: exid/rm_text_id.csv, error: ["rm_text_id.csv:2:", "column 'recordingId': expected an integer, got 'one'"]}
    - {file: exid/tm_negative_width.csv, error: ["tm_negative_width.csv:3:", "column 'width': expected a size > 0 [m], got '-1.9'"]}
    - {file: exid/tm_zero_length.csv, error: ["tm_zero_length.csv:2:", "column 'length': expected a size > 0 [m], got '0'"]}
    - {file: exid/tm_nan_width.csv, error: ["tm_nan_width.csv:3:", "column 'width': expected a finite number, got 'nan'"]}
    - {file: exid/tm_duplicate_track.csv, error: ["tm_duplicate_track.csv:4:", "column 'trackId': track 0 appears twice (also on line 2)"]}
    - {file: exid/tm_final_before_initial.csv, error: ["tm_final_before_initial.csv:3:", "column 'finalFrame': expected a frame >= initialFrame 3, got 0"]}
    - {file: exid/tm_missing_class_column.csv, error: ["tm_missing_class_column.csv:1:", "column 'class': missing column"]}
    - {file: exid/tm_duplicate_column.csv, error: ["tm_duplicate_column.csv:1:", "column 'width': appears twice in the header"]}
    - {file: exid/tm_other_recording.csv, error: ["tm_other_recording.csv:3:", "column 'recordingId': expected 1 (the recording's id), got '2'"]}
    - {file: exid/tm_truncated_row.csv, error: ["tm_truncated_row.csv:3:", "expected 8 comma-separated fields as in the header, got 4"]}
    - {file: exid/tracks_nan_x.csv, error: ["tracks_nan_x.csv:4:", "column 'xCenter': expected a finite number, got 'nan'"]}
    - {file: exid/tracks_inf_velocity.csv, error: ["tracks_inf_velocity.csv:7:", "column 'xVelocity': expected a finite number, got 'inf'"]}
    - {file: exid/tracks_negative_inf_heading.csv, error: ["tracks_negative_inf_heading.csv:5:", "column 'heading': expected a finite number, got '-inf'"]}
    - {file: exid/tracks_negative_width.csv, error: ["tracks_negative_width.csv:8:", "column 'width': expected a size > 0 [m], got '-1.9'"]}
    - {file: exid/tracks_zero_length.csv, error: ["tracks_zero_length.csv:2:", "column 'length': expected a size > 0 [m], got '0'"]}
    - {file: exid/tracks_nan_in_list.csv, error: ["tracks_nan_in_list.csv:3:", "column 'lonLaneletPos': expected a ';'-separated list of finite numbers, got 'nan'"]}
    - {file: exid/tracks_bad_list_item.csv, error: ["tracks_bad_list_item.csv:6:", "column 'laneletId': expected a ';'-separated list of integers, got '11;x' (item 'x')"]}
    - {file: exid/tracks_frames_out_of_order.csv, error: ["tracks_frames_out_of_order.csv:4:", "column 'frame': frames of track 0 out of order: expected a frame after 2 (line 3), got 1"]}
    - {file: exid/tracks_repeated_frame.csv, error: ["tracks_repeated_frame.csv:4:", "column 'frame': frames of track 0 out of order: expected a frame after 1 (line 3), got 1"]}
    - {file: exid/tracks_duplicate_column.csv, error: ["tracks_duplicate_column.csv:1:", "column 'xCenter': appears twice in the header"]}
    - {file: exid/tracks_missing_column.csv, error: ["tracks_missing_column.csv:1:", "column 'yCenter': missing column"]}
    - {file: exid/tracks_truncated.csv, error: ["tracks_truncated.csv:9:", "expected 36 comma-separated fields as in the header, got 16"]}
    - {file: exid/tracks_unknown_track.csv, error: ["tracks_unknown_track.csv:9:", "column 'trackId': track 7 is not in 01_tracksMeta.csv"]}
    - {file: exid/tracks_missing_row.csv, error: ["01_tracksMeta.csv:3:", "column 'numFrames': track 1 has numFrames 4, but tracks_missing_row.csv has 3 rows for it"]}
    - {file: exid/tracks_other_recording.csv, error: ["tracks_other_recording.csv:5:", "column 'recordingId': expected 1 (recordingId of 01_recordingMeta.csv), got '2'"]}
    - {file: exid/tracks_fractional_frame.csv, error: ["tracks_fractional_frame.csv:3:", "column 'frame': expected an integer, got '1.5'"]}
    - {file: exid/tracks_text_position.csv, error: ["tracks_text_position.csv:6:", "column 'yCenter': expected a number, got 'north'"]}
    - {file: exid/tracks_empty.csv, error: ["tracks_empty.csv:", "the file is empty (expected a header line)"]}
    - {file: exid/tracks_header_only.csv, error: ["01_tracksMeta.csv:2:", "column 'trackId': track 0 has no rows in tracks_header_only.csv"]}
    - {file: exid/tracks_no_such_file.csv, missing: true, error: ["cannot open the file (missing or unreadable)"]}

# LoadScenario; stage load also LoadedScenario::Load (reads the recording and the map, resolves
# the target lane), as the runner does before writing anything. `type` is the error's type.
scenarios:
  valid: [scenarios/small.yaml]
  cases:
    - {file: scenarios/ego_track_missing.yaml, type: YamlError, error: ["ego_track_missing.yaml:6:", "key 'ego_track_id': expected a track of recording 1 (2 tracks in", "got 5"]}
    - {file: scenarios/typo_required_key.yaml, type: YamlError, error: ["typo_required_key.yaml:6:", "key 'ego_track_id': expected a value (the key is required), got no such key (is 'ego_trak_id' on line 6 a misspelling?)"]}
    - {file: scenarios/typo_optional_key.yaml, type: YamlError, error: ["typo_optional_key.yaml:3:", "key 'descripton': expected one of the keys name, description", "got an unknown key"]}
    - {file: scenarios/quoted_number.yaml, type: YamlError, error: ["quoted_number.yaml:5:", "key 'recording_id': expected an integer, got string '1'"]}
    - {file: scenarios/duration_text.yaml, type: YamlError, error: ["duration_text.yaml:8:", "key 'duration_s': expected a number, got 'twenty'"]}
    - {file: scenarios/duration_inf.yaml, type: YamlError, error: ["duration_inf.yaml:8:", "key 'duration_s': expected a finite number, got '.inf'"]}
    - {file: scenarios/duration_nan.yaml, type: YamlError, error: ["duration_nan.yaml:8:", "key 'duration_s': expected a number > 0, got '.nan'"]}
    - {file: scenarios/negative_duration.yaml, type: YamlError, error: ["negative_duration.yaml:8:", "key 'duration_s': expected a number > 0, got '-1'"]}
    - {file: scenarios/negative_ego_track.yaml, type: YamlError, error: ["negative_ego_track.yaml:6:", "key 'ego_track_id': expected a number >= 0, got '-3'"]}
    - {file: scenarios/start_frame_outside_track.yaml, type: YamlError, error: ["start_frame_outside_track.yaml:7:", "key 'start_frame': expected a frame in [0, 3], where ego track 0 exists, got 10"]}
    - {file: scenarios/duration_past_recording.yaml, type: YamlError, error: ["duration_past_recording.yaml:8:", "key 'duration_s': expected at most 0.12 s (the recording's last frame is 3", "got 5"]}
    - {file: scenarios/missing_dataset_dir.yaml, type: YamlError, error: ["missing_dataset_dir.yaml:4:", "key 'dataset_dir': expected a dataset folder holding data/ and maps/, got '../datasets/nowhere'"]}
    - {file: scenarios/missing_recording.yaml, type: YamlError, error: ["missing_recording.yaml:5:", "key 'recording_id': expected a recording of the dataset at", "got 42 (missing file", "42_recordingMeta.csv)"]}
    - {file: scenarios/duplicate_key.yaml, type: YamlError, error: ["duplicate_key.yaml:10:", "key 'start_frame': expected each key once, got a duplicate (first on line 7)"]}
    - {file: scenarios/truncated.yaml, type: YamlError, error: ["truncated.yaml:", "invalid YAML"]}
    - {file: scenarios/not_a_mapping.yaml, type: YamlError, error: ["not_a_mapping.yaml:2:", "key '<document>': expected a mapping, got a sequence"]}
    - {file: scenarios/empty.yaml, type: YamlError, error: ["empty.yaml:", "key '<document>': expected a mapping, got null"]}
    - {file: scenarios/bad_traffic_mode.yaml, type: YamlError, error: ["bad_traffic_mode.yaml:10:", "key 'traffic.mode': expected one of replay, reactive, hybrid, got 'chaotic'"]}
    - {file: scenarios/no_such_scenario.yaml, missing: true, type: YamlError, error: ["cannot open the file (missing or unreadable)"]}
    - {file: scenarios/target_lanelet_missing.yaml, stage: load, type: YamlError, error: ["target_lanelet_missing.yaml:9:", "key 'target_lanelet_id': expected a lanelet of", "location1.osm (2 lanes), got 99"]}
    - {file: scenarios/bad_map_dataset.yaml, names: datasets/bad_map/maps/lanelet2/1_bad/location1.osm, stage: load, type: MapError, error: ["datasets/bad_map/maps/lanelet2/1_bad/location1.osm: empty map: no lanelets"]}
    - {file: scenarios/bad_tracks_dataset.yaml, names: datasets/bad_tracks/data/01_tracks.csv, stage: load, type: RecordingFormatError, error: ["datasets/bad_tracks/data/01_tracks.csv:4:", "column 'xCenter': expected a finite number, got 'nan'"]}

# LoadExperimentConfig (loads and checks the scenarios and constructs every planner); stage run
# means the config loads and RunExperiment fails (when it loads the scenario's recording and map,
# before it writes anything); stage maps is a run failure that run_experiment finds before any
# run starts and before --resume reads the folder (CheckScenarioMaps: every map, every target). bad_config_test also runs run_experiment on every case with an
# output folder holding an earlier run's results: exit status non-zero, this one error on
# stderr, the folder unchanged.
experiments:
  valid: [experiments/small.yaml]
  cases:
    - {file: experiments/typo_key.yaml, type: YamlError, error: ["typo_key.yaml:10:", "key 'contol_period_s': expected one of the keys name, seed, runs, control_period_s", "got an unknown key"]}
    - {file: experiments/typo_nested_key.yaml, type: YamlError, error: ["typo_nested_key.yaml:10:", "key 'vehicle_limits.a_mx_mps2': expected one of the keys a_min_mps2, a_max_mps2, dtheta_max_deg, got an unknown key"]}
    - {file: experiments/typo_required_key.yaml, type: YamlError, error: ["typo_required_key.yaml:7:", "key 'planners': expected a value (the key is required), got no such key (is 'planers' on line 7 a misspelling?)"]}
    - {file: experiments/typo_planner_key.yaml, type: YamlError, error: ["typo_planner_key.yaml:8:", "key 'planners[0].type': expected a value (the key is required), got no such key (is 'typ' on line 8 a misspelling?)"]}
    - {file: experiments/wrong_type_runs.yaml, type: YamlError, error: ["wrong_type_runs.yaml:4:", "key 'runs': expected an integer, got 'many'"]}
    - {file: experiments/wrong_type_scenarios.yaml, type: YamlError, error: ["wrong_type_scenarios.yaml:6:", "key 'scenarios': expected a sequence, got '../scenarios/small.yaml'"]}
    - {file: experiments/wrong_type_write_traces.yaml, type: YamlError, error: ["wrong_type_write_traces.yaml:5:", "key 'write_traces': expected true or false, got string 'yes'"]}
    - {file: experiments/negative_runs.yaml, type: YamlError, error: ["negative_runs.yaml:4:", "key 'runs': expected a number > 0, got '-3'"]}
    - {file: experiments/inf_control_period.yaml, type: YamlError, error: ["inf_control_period.yaml:10:", "key 'control_period_s': expected a finite number, got '.inf'"]}
    - {file: experiments/nan_v_des.yaml, type: YamlError, error: ["nan_v_des.yaml:10:", "key 'v_des_mps': expected a number > 0, got '.nan'"]}
    - {file: experiments/inf_planner_budget.yaml, type: YamlError, error: ["inf_planner_budget.yaml:9:", "key 'planners[1].budget_ms': expected a finite number, got '.inf'"]}
    - {file: experiments/dtheta_out_of_range.yaml, type: YamlError, error: ["dtheta_out_of_range.yaml:10:", "key 'vehicle_limits.dtheta_max_deg': expected a number in [0, 45], got '90'"]}
    - {file: experiments/missing_scenario_file.yaml, type: YamlError, error: ["missing_scenario_file.yaml:6:", "key 'scenarios[0]': expected an existing scenario file, got", "no_such_scenario.yaml' (not found)"]}
    - {file: experiments/scenario_glob_no_match.yaml, type: YamlError, error: ["scenario_glob_no_match.yaml:6:", "key 'scenarios[0]': expected a glob that matches at least one scenario file, got", "no_such_*.yaml', which matches none"]}
    - {file: experiments/scenario_index_missing.yaml, type: YamlError, error: ["scenario_index_missing.yaml:6:", "key 'scenarios[0].index': expected an existing scenario index (a CSV file such as index.csv), got", "no_such_index.csv' (not found)"]}
    - {file: experiments/scenario_index_typo_key.yaml, type: YamlError, error: ["scenario_index_typo_key.yaml:6:", "key 'scenarios[0].were': expected one of the keys index, where, limit, got an unknown key"]}
    - {file: experiments/scenario_index_bad_filter.yaml, type: YamlError, error: ["scenario_index_bad_filter.yaml:6:", "key 'scenarios[0].where': expected a filter over the columns of small_index.csv, got 'location = 1' (column 10: expected '==' to compare, got a single '=')"]}
    - {file: experiments/scenario_index_unknown_column.yaml, type: YamlError, error: ["scenario_index_unknown_column.yaml:6:", "key 'scenarios[0].where'", "got 'densty > 10' (column 1: unknown column 'densty' (the columns of small_index.csv: scenario, file, location, density_veh_per_km))"]}
    - {file: experiments/scenario_index_no_match.yaml, type: YamlError, error: ["scenario_index_no_match.yaml:6:", "key 'scenarios[0].where': expected a filter that matches at least one of the 1 scenario of small_index.csv, got 'location == 3', which matches none"]}
    - {file: experiments/scenario_index_short_row.yaml, names: indexes/short_row.csv, type: YamlError, error: ["short_row.csv:3: expected 4 fields (one per column of the header), got 3"]}
    - {file: experiments/bad_scenario.yaml, names: scenarios/ego_track_missing.yaml, type: YamlError, error: ["ego_track_missing.yaml:6:", "key 'ego_track_id': expected a track of recording 1", "got 5"]}
    - {file: experiments/bad_scenario_typo.yaml, names: scenarios/typo_optional_key.yaml, type: YamlError, error: ["typo_optional_key.yaml:3:", "key 'descripton'", "got an unknown key"]}
    - {file: experiments/unknown_planner_type.yaml, type: YamlError, error: ["unknown_planner_type.yaml:9:", "key 'planners[1].type': expected a planner type (", "idm_mobil", "got 'idm_mobli'"]}
    - {file: experiments/duplicate_planner_name.yaml, type: YamlError, error: ["duplicate_planner_name.yaml:9:", "key 'planners[1].name': expected a unique planner name, got 'human' again"]}
    - {file: experiments/bad_planner_param.yaml, type: YamlError, error: ["bad_planner_param.yaml:9:", "key 'planners[1].params.no_such_param'", "got an unknown key"]}
    - {file: experiments/invalid_params_idm_mobil.yaml, type: YamlError, error: ["invalid_params_idm_mobil.yaml:10:", "key 'planners[1].params': expected parameters the planner accepts, got ", "v_des must be > 0"]}
    - {file: experiments/invalid_params_pdm_rules.yaml, type: YamlError, error: ["invalid_params_pdm_rules.yaml:10:", "key 'planners[1].params': expected parameters the planner accepts, got ", "step_s must be > 0 and < horizon_s"]}
    - {file: experiments/invalid_params_mpc.yaml, type: YamlError, error: ["invalid_params_mpc.yaml:10:", "key 'planners[1].params': expected parameters the planner accepts, got ", "knot_s must not exceed horizon_s"]}
    - {file: experiments/invalid_params_ompl_sst.yaml, type: YamlError, error: ["invalid_params_ompl_sst.yaml:10:", "key 'planners[1].params': expected parameters the planner accepts, got ", "min_plan_duration_s must be > 0 and < horizon_s"]}
    - {file: experiments/invalid_params_pomdp_abt.yaml, type: YamlError, error: ["invalid_params_pomdp_abt.yaml:10:", "key 'planners[1].params': expected parameters the planner accepts, got ", "observation.update_threshold_m must be finite and >= 0"]}
    - {file: experiments/duplicate_key.yaml, type: YamlError, error: ["duplicate_key.yaml:10:", "key 'runs': expected each key once, got a duplicate (first on line 4)"]}
    - {file: experiments/truncated.yaml, type: YamlError, error: ["truncated.yaml:", "invalid YAML"]}
    - {file: experiments/empty.yaml, type: YamlError, error: ["empty.yaml:1:", "key '<document>': expected a mapping, got null"]}
    - {file: experiments/missing_planners.yaml, type: YamlError, error: ["missing_planners.yaml:2:", "key 'planners': expected a value (the key is required), got no such key"]}
    - {file: experiments/sweep_unknown_setting.yaml, type: YamlError, error: ["sweep_unknown_setting.yaml:12:", "key 'sweep.parameters[0].setting': expected a sweepable setting (control_period_s", "got 'sensing_range'"]}
    - {file: experiments/no_such_config.yaml, missing: true, type: YamlError, error: ["cannot open the file (missing or unreadable)"]}
    - {file: experiments/bad_map_scenario.yaml, names: datasets/bad_map/maps/lanelet2/1_bad/location1.osm, stage: maps, type: MapError, error: ["datasets/bad_map/maps/lanelet2/1_bad/location1.osm: empty map: no lanelets"]}
    - {file: experiments/bad_tracks_scenario.yaml, names: datasets/bad_tracks/data/01_tracks.csv, stage: run, type: RecordingFormatError, error: ["datasets/bad_tracks/data/01_tracks.csv:4:", "column 'xCenter': expected a finite number, got 'nan'"]}
    - {file: experiments/bad_target_lanelet.yaml, names: scenarios/target_lanelet_missing.yaml, stage: maps, type: YamlError, error: ["target_lanelet_missing.yaml:9:", "key 'target_lanelet_id': expected a lanelet of", "location1.osm (2 lanes), got 99"]}
