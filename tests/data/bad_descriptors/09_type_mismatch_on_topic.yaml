deployment: type_mismatch
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    ports: {command: /c, measurement: /ocp/health}
# expect: {file}:5:39: error: components.plant.ports.measurement: expected type ocp::msg::Health on /ocp/health (as bound by the framework), found port type ocp::msg::Signal
