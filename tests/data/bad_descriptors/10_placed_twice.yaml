deployment: placed_twice
processes:
  a: [plant]
  b: [plant, controller]
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
  controller: {type: ocp.demo.PiController, ports: {setpoint: /s, measurement: /m, command: /c}}
# expect: {file}:4:7: error: processes.b: expected each component in exactly one process, found 'plant' placed in 'a' too (at {file}:3:7)
