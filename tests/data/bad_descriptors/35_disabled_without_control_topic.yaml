deployment: broken
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    enabled: false
    ports: {command: /c, measurement: /m}
# expect: {file}:5:14: error: components.plant.enabled: expected a control_topic in the deployment (how else would the component be started?), found enabled: false without one
