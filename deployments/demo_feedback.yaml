# A set point, a PI controller and a first-order plant in a feedback loop, at three rates.
# The framework's demo and the reference deployment of its lockstep tests.
deployment: demo_feedback
description: square-wave set point tracked by a PI controller around a first-order plant
domain: 0
seed: 1
clock: {mode: lockstep, tick_hz: 100, speed: max}
stop: {after_s: 20}

processes:                       # used by the multi-process launcher
  reference: [setpoint]
  control: [controller]
  plant: [plant]

components:
  setpoint:
    type: ocp.demo.SetPoint
    tasks: {step: {rate_hz: 10}}
    params: {amplitude: 1.0, period_s: 4.0}
    ports: {setpoint: /demo/setpoint}
  controller:
    type: ocp.demo.PiController
    tasks: {step: {rate_hz: 50}}
    params: {kp: 2.0, ki: 1.0, u_min: -5.0, u_max: 5.0}
    ports:
      setpoint: /demo/setpoint
      measurement: {topic: /demo/measurement, max_age_s: 0.05}
      command: /demo/command
  plant:
    type: ocp.demo.FirstOrderPlant
    tasks: {step: {rate_hz: 100}}
    params: {pole_radps: 1.0, gain: 2.0}
    ports: {command: /demo/command, measurement: /demo/measurement}
