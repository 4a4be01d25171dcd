deployment: h
clock: {tick_hz: 100}
health: {rate_hz: 3}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:3:19: error: health.rate_hz: expected a rate that divides clock.tick_hz 100, found 3
