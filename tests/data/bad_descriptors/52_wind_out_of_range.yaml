deployment: hurricane
components:
  sim:
    type: ocp.aircraft_sim.Aircraft
    tasks: {step: {rate_hz: 100}}
    params: {wind: {speed_mps: 1e308}}
    ports: {command: /ap/surfaces, state: /sim/state, sensors: /sim/sensors}
# expect: {file}:6:32: error: components.sim.params.wind.speed_mps: expected a number in [0, 60], found '1e308'
