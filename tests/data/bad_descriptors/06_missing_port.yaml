deployment: missing_port
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    ports: {measurement: /m}
# expect: {file}:3:3: error: components.plant.ports.command: expected a topic for the required input 'command' (ocp::msg::Signal), found no binding
