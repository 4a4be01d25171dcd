deployment: placed_nowhere
processes:
  a: [plant]
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
  controller: {type: ocp.demo.PiController, ports: {setpoint: /s, measurement: /m, command: /c}}
# expect: {file}:6:3: error: processes: expected each component in exactly one process, found 'controller' in none
