deployment: unknown_process_member
processes:
  vehicle: [plant, autopilot]
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:3:20: error: processes.vehicle: expected the name of a component of this deployment, found 'autopilot'
