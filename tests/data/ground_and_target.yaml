# waypoint_flight plus the ground station and a target: a timeline that starts the target
# (which begins stopped), injects a 50 % aileron failure through a ground command, places a
# pop-up obstacle ahead of the UAV, moves the target, stops it and ends the mission; the target
# measured from the UAV. Used by mission_test and distributed_test.
extends: ../../deployments/waypoint_flight.yaml
deployment: ground_and_target
stop: {after_s: 60}
control_topic: /ground/commands  # start_component / stop_component act on any component
processes:
  aircraft: [sim, target]
  avionics: [autopilot, tracker]
  ground: [ground]
components:
  sim:
    ports: {ground: /ground/commands}
  ground:
    type: ocp.ground_station.GroundStation
    tasks: {step: {rate_hz: 10}}
    params:
      timeline:
        - {at_s: 5, command: start_component, target: target}
        - {at_s: 10, command: actuator_failure, target: sim, channel: aileron, kind: effectiveness, value: 0.5}
        - {at_s: 12, command: popup_obstacle, distance_ahead_m: 300, radius_m: 40}
        - {at_s: 20, command: move_target, v_north_mps: 0, v_east_mps: -15}
        - {at_s: 40, command: stop_component, target: target}
        - {at_s: 45.05, command: end_mission}
    ports: {uav: /sim/state, commands: /ground/commands, obstacles: /ground/obstacles}
  target:
    type: ocp.target.Target
    enabled: false                 # until the timeline starts it
    tasks: {step: {rate_hz: 10}}
    params: {initial: {north_m: 1500, east_m: 200, speed_mps: 15, course_deg: 180}}
    ports: {uav: /sim/state, ground: /ground/commands, measurement: /target/measurement, truth: /target/truth}
  tracker:
    type: ocp.sr_spf.TargetTracker
    tasks: {step: {rate_hz: 10}}
    ports: {target_measurement: /target/measurement, sensors: /sim/sensors, target: /tracker/target}
