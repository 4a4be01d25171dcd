deployment: broken
components:
  ground:
    type: ocp.ground_station.GroundStation
    ports: {commands: /ground/commands}
    params:
      timeline:
        - {at_s: 10, command: popup_obstacle, distance_ahead_m: 300, radius_m: 50}
        - {at_s: 20, command: actuator_failure, channel: aileron, kind: effectivness, value: 0.5}
        - {at_s: 30, command: end_mission, after: 3}
# expect: {file}:9:73: error: components.ground.params.timeline[1].kind: expected one of: clear, effectiveness, stuck, floating, found 'effectivness'
# expect: {file}:10:44: error: components.ground.params.timeline[2].after: expected one of the keys at_s, command, target, found the unknown key 'after'
