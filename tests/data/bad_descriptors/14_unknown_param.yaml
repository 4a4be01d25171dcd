deployment: unknown_param
components:
  controller:
    type: ocp.demo.PiController
    params: {kp: 1.0, kd: 0.5}
    ports: {setpoint: /s, measurement: /m, command: /c}
# expect: {file}:5:23: error: components.controller.params.kd: expected one of the parameters kp, ki, u_min, u_max, found the unknown parameter 'kd'
