deployment: bad_topic_name
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    ports: {command: vehicle command, measurement: /m}
# expect: {file}:5:22: error: components.plant.ports.command: expected a topic name like /vehicle/sensors, found 'vehicle command'
