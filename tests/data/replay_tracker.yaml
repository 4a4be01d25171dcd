# Integration test via recorded topics (mission_test, Replay.*): the target measurements and the
# sensor reports (the GPS fixes: the measurements' origin) of recordings/tracker_run.mcap
# replayed into the SR-SPF target tracker, its output recorded and
# compared with the recording's own /tracker/target (replay_tracker_tolerances.yaml).
deployment: replay_tracker
description: the target tracker on recorded measurements
seed: 1
clock: {mode: lockstep, tick_hz: 100, speed: max}
stop: {after_s: 45.1}
components:
  replay:
    type: ocp.recorder.Replayer
    tasks: {replay: {rate_hz: 100}}
    params: {file: recordings/tracker_run.mcap, topics: [/target/measurement, /sim/sensors]}
  tracker:                         # as in ground_and_target.yaml
    type: ocp.sr_spf.TargetTracker
    tasks: {step: {rate_hz: 10}}
    ports: {target_measurement: /target/measurement, sensors: /sim/sensors, target: /tracker/target}
record: {topics: [/tracker/target], file: replay_tracker.mcap}
