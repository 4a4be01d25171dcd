deployment: bad_clock_mode
clock: {mode: fast, tick_hz: 100}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:15: error: clock.mode: expected lockstep or realtime, found 'fast'
