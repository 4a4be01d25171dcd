deployment: optional_unknown
clock: {mode: realtime}
processes:
  plant_side: [plant, setpoint]
  control_side: [control]
supervision:
  optional: [controls]
components:
  plant: {type: ocp.demo.FirstOrderPlant, tasks: {step: {rate_hz: 100}}, ports: {command: /c, measurement: /m}}
  control: {type: ocp.demo.PiController, tasks: {step: {rate_hz: 50}}, ports: {setpoint: /sp, measurement: /m, command: /c}}
  setpoint: {type: ocp.demo.SetPoint, tasks: {step: {rate_hz: 10}}, ports: {setpoint: /sp}}
# expect: {file}:7:14: error: supervision.optional: expected the name of a process of processes:, found 'controls'
