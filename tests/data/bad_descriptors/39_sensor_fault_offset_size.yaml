deployment: broken
components:
  sim:
    type: ocp.aircraft_sim.Aircraft
    tasks: {step: {rate_hz: 100}}
    params:
      sensor_faults:
        - {sensor: gps_position, at_s: 10, until_s: 15, offset: [60, 0]}
# expect: {file}:8:65: error: components.sim.params.sensor_faults[0].offset: expected 3 value(s) for gps_position, found 2 value(s)
