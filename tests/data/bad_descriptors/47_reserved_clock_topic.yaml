deployment: reserved_topic
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /ocp/clock/tick}}
# expect: {file}:3:77: error: components.plant.ports.measurement: expected a topic outside /ocp/ (the framework's; of it only /ocp/health may be bound), found '/ocp/clock/tick'
