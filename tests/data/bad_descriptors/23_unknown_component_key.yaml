deployment: unknown_component_key
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    parameters: {gain: 2}
    ports: {command: /c, measurement: /m}
# expect: {file}:5:5: error: components.plant.parameters: expected one of the keys type, enabled, tasks, params, ports, found the unknown key 'parameters'
