deployment: zero_tick
clock: {tick_hz: 0}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:18: error: clock.tick_hz: expected a positive number, found '0'
