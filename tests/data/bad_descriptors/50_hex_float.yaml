deployment: hex_float
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}, params: {gain: 0x1p3}}
# expect: {file}:3:97: error: components.plant.params.gain: expected a number, found '0x1p3'
