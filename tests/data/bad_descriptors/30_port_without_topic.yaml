deployment: port_without_topic
components:
  controller:
    type: ocp.demo.PiController
    ports: {setpoint: /s, measurement: {max_age_s: 0.1}, command: /c}
# expect: {file}:5:40: error: components.controller.ports.measurement.topic: expected a topic, found nothing
