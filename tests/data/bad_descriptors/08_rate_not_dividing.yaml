deployment: rate_not_dividing
clock: {tick_hz: 100}
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    tasks: {step: {rate_hz: 30}}
    ports: {command: /c, measurement: /m}
# expect: {file}:6:29: error: components.plant.tasks.step.rate_hz: expected a rate that divides clock.tick_hz 100 (tick_hz / n for a whole n >= 1), found 30
