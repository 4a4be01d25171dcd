deployment: bad_clock_threads
clock: {mode: lockstep, tick_hz: 100, threads: 2.5}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:48: error: clock.threads: expected auto or a whole number from 1 to 64, found '2.5'
