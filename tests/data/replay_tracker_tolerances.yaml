# Tolerances for comparing replay_tracker.yaml's output with the golden recording: the tracker
# replayed on the same measurements must agree to rounding; its inputs (the measurements and the
# sensor reports) are not in the replay's output and are left out.
ignore_topics: [/target/measurement, /sim/sensors]
topics:
  /tracker/target:
    position_m: {abs: 1e-9}
    velocity_mps: {abs: 1e-9}
    sqrt_covariance: {abs: 1e-9, rel: 1e-9}
