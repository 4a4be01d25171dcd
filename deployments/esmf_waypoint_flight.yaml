# The SR-ESMF on the way-point flight (its guarantee, docs/results.md experiment 4): the SeaScan flies
# the bow-tie of waypoint_flight.yaml for 3 minutes with every sensor in bounded-noise mode
# (the simulator's default sigmas; the error bound is (N + 2) diag(sigma^2)) and the filter at
# 20 Hz, told those bounds. Calm air: the guarantee needs the disturbance inside its stated bound,
# and Dryden turbulence is Gaussian (unbounded); a steady wind the filter is told is allowed
# (components.esmf.params.wind_ned_mps).
deployment: esmf_waypoint_flight
description: SR-ESMF guaranteed state set on the bow-tie way-point flight, bounded sensors, 3 min
domain: 0
seed: 1
clock: {mode: lockstep, tick_hz: 100, speed: max}
stop: {after_s: 180}

processes:
  aircraft: [sim]
  avionics: [autopilot]
  payload: [esmf]

components:
  sim:
    type: ocp.aircraft_sim.Aircraft
    tasks: {step: {rate_hz: 100}}
    params:
      initial: {airspeed_mps: 25, altitude_m: 100, heading_deg: 0}
      sensors: {bounded: true}
      report_rate_hz: 20
    ports:
      command: /ap/surfaces
      state: /sim/state
      sensors: /sim/sensors
      surfaces: /sim/surfaces
  autopilot:
    type: ocp.flight_computer.FlightComputer
    tasks: {control: {rate_hz: 50}}
    params:
      mode: bow_tie
      altitude_m: 100
      airspeed_mps: 25
      pattern: {center_north_m: 500, center_east_m: 0, length_m: 800, width_m: 400,
                heading_deg: 0, altitude_b_m: 150}
    ports:
      state: /sim/state
      sensors: /sim/sensors
      surfaces: /ap/surfaces
      status: /ap/status
  esmf:
    type: ocp.sr_esmf.SrEsmf
    tasks: {step: {rate_hz: 20}}
    params: {parameter_choice: trace}
    ports:
      sensors: /sim/sensors
      surfaces: /sim/surfaces
      set: /esmf/set
