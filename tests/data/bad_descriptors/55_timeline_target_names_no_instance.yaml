deployment: bad_target
control_topic: /ground/commands
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
  ground:
    type: ocp.ground_station.GroundStation
    params:
      timeline:
        - {at_s: 1, command: stop_component, target: plnat}
    ports: {commands: /ground/commands}
# expect: {file}:9:54: error: components.ground.params.timeline[0].target: expected a component instance of this deployment, found 'plnat'
