deployment: missing_rate
components:
  setpoint:
    type: ocp.demo.SetPoint
    ports: {setpoint: /s}
# expect: {file}:3:3: error: components.setpoint.tasks.step.rate_hz: expected a rate for the periodic task 'step', found none
