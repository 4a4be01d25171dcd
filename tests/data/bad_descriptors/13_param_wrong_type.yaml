deployment: param_wrong_type
components:
  controller:
    type: ocp.demo.PiController
    params: {kp: fast}
    ports: {setpoint: /s, measurement: /m, command: /c}
# expect: {file}:5:18: error: components.controller.params.kp: expected a number, found 'fast'
