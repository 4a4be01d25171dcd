deployment: max_age_on_output
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    ports: {command: /c, measurement: {topic: /m, max_age_s: 0.1}}
# expect: {file}:5:39: error: components.plant.ports.measurement: expected max_age_s on input ports only, found max_age_s on the output 'measurement'
