deployment: unknown_type
components:
  plant:
    type: ocp.demo.FirstOrderPlnat
    ports: {command: /c, measurement: /m}
# expect: {file}:4:11: error: components.plant.type: expected a registered component type (closest: ocp.demo.FirstOrderPlant; `ocp list` shows all), found 'ocp.demo.FirstOrderPlnat'
