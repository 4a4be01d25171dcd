# hil_waypoint_flight.yaml in lockstep: the same vehicle and payload processes and the same
# MAVLink v2 frames, carried over two topics instead of UDP (`transport: topic` of the bridge and
# the endpoint; a datagram written at tick k is read at tick k + 1). The run is deterministic:
# bit-identical from run to run and in one process or two (tests/distributed_test.cpp), and its
# way points and flight compare with hil_waypoint_flight_dds.yaml, the mission without the link.
extends: hil_waypoint_flight.yaml
deployment: hil_waypoint_flight_lockstep
description: HIL over MAVLink in lockstep, the frames over two topics, vehicle and payload processes
clock: {mode: lockstep, tick_hz: 100, speed: max}
supervision: ~
components:
  endpoint:
    params: {transport: topic}
    ports: {rx: /link/to_vehicle, tx: /link/to_payload}
  bridge:
    params: {transport: topic}
    ports: {rx: /link/to_payload, tx: /link/to_vehicle}
