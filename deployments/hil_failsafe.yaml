# The failsafe of the MAVLink link (deployments/hil_waypoint_flight.yaml): at 6 s a ground
# station in the payload process stops the bridge, as a hung payload would; the vehicle's endpoint
# sees no setpoint for 0.5 s and the flight computer loiters where the aircraft is. At 10 s the
# bridge starts again; after a second of setpoints it asks for the external mode and the flight
# computer flies the payload's way points again. Its own UDP ports, so that it can run beside
# hil_waypoint_flight.yaml.
extends: hil_waypoint_flight.yaml
deployment: hil_failsafe
description: the MAVLink link's failsafe, the payload's bridge stopped at 6 s and started at 10 s
stop: {after_s: 14}
control_topic: /payload/commands

processes:
  vehicle: [sim, autopilot, endpoint]
  payload: [bridge, spp, ground]

components:
  endpoint:
    params:
      udp: {bind_port: 14680, remote_port: 14640}
  bridge:
    params:
      udp: {bind_port: 14640, remote_port: 14680}
  ground:
    type: ocp.ground_station.GroundStation
    tasks: {step: {rate_hz: 10}}
    params:
      timeline:
        - {at_s: 6, command: stop_component, target: bridge}
        - {at_s: 10, command: start_component, target: bridge}
    ports:
      commands: /payload/commands
