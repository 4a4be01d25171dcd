deployment: param_out_of_range
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    params: {pole_radps: -1.0}
    ports: {command: /c, measurement: /m}
# expect: {file}:5:26: error: components.plant.params.pole_radps: expected a number >= 0, found '-1.0'
