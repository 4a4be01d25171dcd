# A required input bound to a topic nobody writes: the start must fail, naming the port.
deployment: unmatched_required
clock: {tick_hz: 100}
stop: {after_s: 1}
processes:
  loop: [setpoint]
  monitor: [stats]
components:
  setpoint: {type: ocp.demo.SetPoint, tasks: {step: {rate_hz: 10}}, ports: {setpoint: /demo/setpoint}}
  stats: {type: ocp.demo.SignalStats, ports: {in: {topic: /external/sensor, required: true}, stats: /demo/stats}}
