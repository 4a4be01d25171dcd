deployment: infinite_tick
clock: {tick_hz: .inf}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:18: error: clock.tick_hz: expected a positive number, found '.inf'
