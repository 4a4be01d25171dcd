deployment: broken
control_topic: /demo/measurement
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    ports: {command: /demo/command, measurement: /demo/measurement}
# expect: {file}:2:16: error: control_topic: expected a topic of type ocp::msg::GroundCommand, found /demo/measurement of type ocp::msg::Signal (as bound by plant.measurement)
