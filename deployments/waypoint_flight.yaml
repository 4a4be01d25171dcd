# The paper's aero-estimation flight (Fig. 4): the SeaScan flies bow-tie patterns with altitude
# changes at 25 m/s for 5 minutes in light turbulence. Simulator and flight computer; the
# estimator missions extend this descriptor.
deployment: waypoint_flight
description: bow-tie patterns with altitude changes, 25 m/s, light turbulence, 5 min
domain: 0
seed: 1
clock: {mode: lockstep, tick_hz: 100, speed: max}
stop: {after_s: 300}

processes:                       # the multi-process launcher: the aircraft and its avionics
  aircraft: [sim]
  avionics: [autopilot]

components:
  sim:
    type: ocp.aircraft_sim.Aircraft
    tasks: {step: {rate_hz: 100}}
    params:
      initial: {airspeed_mps: 25, altitude_m: 100, heading_deg: 0}
      wind: {speed_mps: 3, from_deg: 240, turbulence: light}
      report_rate_hz: 20
    ports:
      command: /ap/surfaces
      state: /sim/state
      sensors: /sim/sensors
      wind: /sim/wind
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
