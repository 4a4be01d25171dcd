# Makes tests/data/recordings/tracker_run.mcap (scripts/make_test_recordings.sh): the
# ground_and_target mission, recording the target measurements and the sensor reports (the
# tracker's inputs: its measurement origin is the GPS fix) and the tracker's output, the golden
# reference of replay_tracker.yaml.
extends: ground_and_target.yaml
deployment: record_tracker
record: {topics: [/target/measurement, /sim/sensors, /tracker/target], file: tracker_run.mcap, compression: zstd}
