# bad-input corpus (tests/bad_inputs/expected.yaml): a sequence instead of a mapping
- name: bad_inputs_small
- recording_id: 1
