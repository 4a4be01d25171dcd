# The payload and the vehicle split by MAVLink, as in the paper's HIL setup (DOI 10.2514/1.29719,
# section "Hardware-in-the-Loop"): the vehicle process (simulator, flight computer and its MAVLink
# endpoint) and the payload process (the MAVLink bridge and the SPP) share no DDS topic, only
# MAVLink v2 over UDP loopback. The SPP plans from the vehicle's telemetry (the bridge's state) to
# a goal 2 km north-east; its active way point streams to the vehicle as PX4 offboard setpoints at
# 20 Hz; the endpoint enters the external mode on the bridge's request (after a second of
# stream) and the flight computer flies the setpoints. If the payload stops, the endpoint's
# failsafe makes the flight computer loiter where it is. Real time.
deployment: hil_waypoint_flight
description: HIL over MAVLink UDP loopback, vehicle and payload processes, SPP way points as PX4 offboard setpoints
domain: 0
seed: 1
clock: {mode: realtime, tick_hz: 100, speed: 1}
stop: {after_s: 40}

processes:
  vehicle: [sim, autopilot, endpoint]
  payload: [bridge, spp]
supervision:
  optional: [payload]     # the payload computer may die: the launcher reports it, the vehicle flies on

components:
  sim:
    type: ocp.aircraft_sim.Aircraft
    tasks: {step: {rate_hz: 100}}
    params:
      initial: {airspeed_mps: 25, altitude_m: 100, heading_deg: 0}
      wind: {speed_mps: 3, from_deg: 240, turbulence: light}
      report_rate_hz: 20
    ports:
      command: /ap/surfaces
      state: /sim/state
      sensors: /sim/sensors
  autopilot:
    type: ocp.flight_computer.FlightComputer
    tasks: {control: {rate_hz: 50}}
    params:
      mode: waypoints                # its own plan until the external mode is asked for
      altitude_m: 100
      airspeed_mps: 25
      waypoints: [{north_m: 3000, east_m: 0}]
    ports:
      state: /sim/state
      sensors: /sim/sensors
      waypoints: /link/waypoints
      ground: /vehicle/commands
      surfaces: /ap/surfaces
      status: /ap/status
  endpoint:
    type: ocp.fc.MavlinkEndpoint
    tasks: {io: {rate_hz: 50}}
    params:
      udp: {bind_port: 14580, remote_port: 14540}
      flight_computer: autopilot
    ports:
      state: /sim/state
      waypoints: /link/waypoints
      commands: /vehicle/commands
  bridge:
    type: ocp.io.MavlinkBridge
    tasks: {io: {rate_hz: 50}}
    params:
      udp: {bind_port: 14540, remote_port: 14580}
    ports:
      waypoints: /spp/waypoints
      state: /payload/vehicle
  spp:
    type: ocp.spp.Spp
    tasks: {plan: {rate_hz: 1}, guide: {rate_hz: 10}}
    params:
      mode: goal
      goal: {north_m: 1500, east_m: 1500}
      min_turn_radius_m: 110
      altitude_m: 120
    ports:
      state: /payload/vehicle
      path: /spp/path
      waypoints: /spp/waypoints
      options: /spp/options
