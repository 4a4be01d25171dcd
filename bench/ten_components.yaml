# The lockstep throughput benchmark: ten components, three feedback loops and a monitor, at the
# rates of the demo (set point 10 Hz, controller 50 Hz, plant 100 Hz), ticking at 100 Hz.
deployment: ten_components
clock: {mode: lockstep, tick_hz: 100, speed: max}
stop: {after_s: 100}
components:
  sp1: {type: ocp.demo.SetPoint, tasks: {step: {rate_hz: 10}}, ports: {setpoint: /l1/sp}}
  pi1: {type: ocp.demo.PiController, tasks: {step: {rate_hz: 50}}, params: {kp: 2, ki: 1},
        ports: {setpoint: /l1/sp, measurement: /l1/y, command: /l1/u}}
  plant1: {type: ocp.demo.FirstOrderPlant, tasks: {step: {rate_hz: 100}}, ports: {command: /l1/u, measurement: /l1/y}}
  sp2: {type: ocp.demo.SetPoint, tasks: {step: {rate_hz: 10}}, params: {period_s: 3}, ports: {setpoint: /l2/sp}}
  pi2: {type: ocp.demo.PiController, tasks: {step: {rate_hz: 50}}, params: {kp: 1, ki: 2},
        ports: {setpoint: /l2/sp, measurement: /l2/y, command: /l2/u}}
  plant2: {type: ocp.demo.FirstOrderPlant, tasks: {step: {rate_hz: 100}}, params: {pole_radps: 2}, ports: {command: /l2/u, measurement: /l2/y}}
  sp3: {type: ocp.demo.SetPoint, tasks: {step: {rate_hz: 10}}, params: {period_s: 5}, ports: {setpoint: /l3/sp}}
  pi3: {type: ocp.demo.PiController, tasks: {step: {rate_hz: 50}}, params: {kp: 3, ki: 0.5},
        ports: {setpoint: /l3/sp, measurement: /l3/y, command: /l3/u}}
  plant3: {type: ocp.demo.FirstOrderPlant, tasks: {step: {rate_hz: 100}}, params: {gain: 0.5}, ports: {command: /l3/u, measurement: /l3/y}}
  stats: {type: ocp.demo.SignalStats, ports: {in: /l1/y, stats: /l1/stats}}
