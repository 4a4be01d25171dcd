deployment: unknown_port
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    ports: {command: /c, measurement: /m, state: /s}
# expect: {file}:5:50: error: components.plant.ports.state: expected a port of ocp.demo.FirstOrderPlant (command, measurement), found the unknown port 'state'
