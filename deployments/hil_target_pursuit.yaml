# The pursuit of target_pursuit.yaml split by MAVLink as the paper's HIL was (DOI 10.2514/1.29719,
# section "Hardware-in-the-Loop"): the vehicle process (simulator, flight computer, MAVLink
# endpoint) and the payload process (bridge, the target's sensor, the SR-SPF target tracker, the
# SPP in pursuit) share only MAVLink v2 over UDP loopback. The target's simulator stands for the
# payload's own sensor: it measures range and bearing from the vehicle's telemetry (the bridge's
# state), the tracker takes the measurement's own origin, and the SPP plans the intercept from the
# telemetry; its active way point streams to the vehicle as PX4 offboard setpoints. Real time;
# hil_target_pursuit_lockstep.yaml is the same over topics in lockstep.
extends: hil_waypoint_flight.yaml
deployment: hil_target_pursuit
description: HIL over MAVLink, SR-SPF target tracking + SPP pursuit in the payload, two passes
stop: {after_s: 300}   # at the latest; the target stops the run after the second pass

processes:
  vehicle: [sim, autopilot, endpoint]
  payload: [bridge, target, tracker, spp]

components:
  sim:
    params:
      initial: {airspeed_mps: 25, altitude_m: 100, heading_deg: 10, north_m: 0, east_m: 0}
  autopilot:
    params: {altitude_m: 100, waypoints: [{north_m: 3000, east_m: 300}]}
  endpoint:
    params:
      udp: {bind_port: 14980, remote_port: 14940}
  bridge:
    params:
      udp: {bind_port: 14940, remote_port: 14980}
  target:
    type: ocp.target.Target
    tasks: {step: {rate_hz: 10}}
    params: {initial: {north_m: 1500, east_m: 150, speed_mps: 15, course_deg: 175}, stop_after_passes: 2}
    ports: {uav: /payload/vehicle, measurement: /target/measurement, truth: /target/truth}
  tracker:
    type: ocp.sr_spf.TargetTracker
    tasks: {step: {rate_hz: 10}}
    params: {origin: measurement}
    ports: {target_measurement: /target/measurement, target: /tracker/target}
  spp:
    params: {mode: pursuit, min_turn_radius_m: 110, goal: ~, altitude_m: 100}
    ports:
      state: /payload/vehicle
      target: /tracker/target
      path: /spp/path
      waypoints: /spp/waypoints
      options: /spp/options
