deployment: negative_rate
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    tasks: {step: {rate_hz: -5}}
    ports: {command: /c, measurement: /m}
# expect: {file}:5:29: error: components.plant.tasks.step.rate_hz: expected a positive number, found '-5'
