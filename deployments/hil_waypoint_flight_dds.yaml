# The mission of hil_waypoint_flight_lockstep.yaml without the MAVLink link: the SPP plans from
# the simulator's state and the flight computer flies its way points in the external mode from
# the start, over DDS topics. What the link adds (float32 telemetry at 50 Hz, the setpoint of the
# active way point, one tick per hop, a second of stream before the external mode) is the
# difference between the two (tests/distributed_test.cpp, docs/hil.md).
extends: hil_waypoint_flight_lockstep.yaml
deployment: hil_waypoint_flight_dds
description: the HIL mission's SPP and flight computer over DDS, no MAVLink link
processes:
  vehicle: [sim, autopilot]
  payload: [spp]
components:
  endpoint: ~
  bridge: ~
  autopilot:
    params: {mode: external}
    ports: {waypoints: /spp/waypoints, ground: ~}
  spp:
    ports: {state: /sim/state}
