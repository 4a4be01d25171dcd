# args: --set plant.params.gain=[1,2]
deployment: bad_set_override
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: --set plant.params.gain=[1,2]: error: components.plant.params.gain: expected a number, found a list of 2
