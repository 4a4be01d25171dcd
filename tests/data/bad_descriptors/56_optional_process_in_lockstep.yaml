deployment: optional_lockstep
clock: {mode: lockstep}
processes:
  plant_side: [plant, setpoint]
  control_side: [control]
supervision:
  optional: [control_side]
components:
  plant: {type: ocp.demo.FirstOrderPlant, tasks: {step: {rate_hz: 100}}, ports: {command: /c, measurement: /m}}
  control: {type: ocp.demo.PiController, tasks: {step: {rate_hz: 50}}, ports: {setpoint: /sp, measurement: /m, command: /c}}
  setpoint: {type: ocp.demo.SetPoint, tasks: {step: {rate_hz: 10}}, ports: {setpoint: /sp}}
# expect: {file}:7:14: error: supervision.optional: expected clock.mode: realtime (in lockstep every tick needs every process), found clock.mode: lockstep
