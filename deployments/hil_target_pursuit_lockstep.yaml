# hil_target_pursuit.yaml in lockstep, the MAVLink frames over two topics (as
# hil_waypoint_flight_lockstep.yaml): deterministic, for tests and for comparing with
# target_pursuit.yaml.
extends: hil_target_pursuit.yaml
deployment: hil_target_pursuit_lockstep
description: HIL target pursuit over MAVLink in lockstep, the frames over two topics
clock: {mode: lockstep, tick_hz: 100, speed: max}
supervision: ~
components:
  endpoint:
    params: {transport: topic}
    ports: {rx: /link/to_vehicle, tx: /link/to_payload}
  bridge:
    params: {transport: topic}
    ports: {rx: /link/to_payload, tx: /link/to_vehicle}
