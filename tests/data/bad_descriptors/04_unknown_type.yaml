deployment: unknown_type
components:
  plant:
    type: ocp.demo.FirstOrderPlnat
    ports: {command: /c, measurement: /m}
# expect: {file}:4:11: error: components.plant.type: expected a registered component type (ocp.demo.FirstOrderPlant, ocp.demo.PiController, ocp.demo.SetPoint, ocp.demo.SignalStats), found 'ocp.demo.FirstOrderPlnat'
