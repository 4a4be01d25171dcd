# The paper's experiment 3: pursuit of a moving target with the SR-SPF tracker and the SPP
# (docs/results.md). The target drives a straight line at 15 m/s; the UAV (25 m/s) starts
# heading nearly opposite to it. The tracker (SR-SPF, constant-velocity model) runs at 10 Hz on
# pseudorange (sigma_R = 1 m) and bearing (sigma_theta = 1 deg) measured from the UAV, and places
# them at the payload's navigation position: the GPS fix on /sim/sensors (4 Hz, 1.5 m), extra-
# polated with the GPS velocity, its error estimated per fix (components/sr_spf/README.md). The
# SPP replans at 1 Hz with the sink at the target's predicted position and eq. (36)'s virtual
# obstacle beside the UAV; its way points go to the flight computer (external mode), which flies
# by each onto the next leg; inside 400 m of the target the SPP re-aims the leg at the intercept
# point at 10 Hz (terminal guidance). After the first pass it keeps pursuing: the second
# rendezvous (the paper restarted the algorithm).
deployment: target_pursuit
description: SR-SPF target tracking + SPP pursuit of a 15 m/s target, two passes
domain: 0
seed: 1
clock: {mode: lockstep, tick_hz: 100, speed: max}
stop: {after_s: 300}   # at the latest; the target stops the run after the second pass

processes:
  aircraft: [sim, target]
  avionics: [autopilot, pursuit]
  payload: [tracker, spp]

components:
  sim:
    type: ocp.aircraft_sim.Aircraft
    tasks: {step: {rate_hz: 100}}
    params:
      initial: {airspeed_mps: 25, altitude_m: 100, heading_deg: 10, north_m: 0, east_m: 0}
      wind: {speed_mps: 3, from_deg: 240, turbulence: light}
      report_rate_hz: 20
    ports:
      command: /ap/surfaces
      state: /sim/state
      sensors: /sim/sensors
  target:
    type: ocp.target.Target
    tasks: {step: {rate_hz: 10}}
    params: {initial: {north_m: 1500, east_m: 150, speed_mps: 15, course_deg: 175}, stop_after_passes: 2}
    ports: {uav: /sim/state, measurement: /target/measurement, truth: /target/truth}
  tracker:
    type: ocp.sr_spf.TargetTracker
    tasks: {step: {rate_hz: 10}}
    # origin: navigation (the default): the measurements are placed at the GPS fix on `sensors`
    ports: {target_measurement: /target/measurement, sensors: /sim/sensors, target: /tracker/target}
  spp:
    type: ocp.spp.Spp
    tasks: {plan: {rate_hz: 1}, guide: {rate_hz: 10}}
    params: {mode: pursuit, min_turn_radius_m: 110}   # terminal_range_m: 400, run_through_m: 300 (defaults)
    ports:
      state: /sim/state
      sensors: /sim/sensors
      target: /tracker/target
      path: /spp/path
      waypoints: /spp/waypoints
      options: /spp/options
  autopilot:
    type: ocp.flight_computer.FlightComputer
    tasks: {control: {rate_hz: 50}}
    params: {mode: external, altitude_m: 100, airspeed_mps: 25}
    ports:
      state: /sim/state
      sensors: /sim/sensors
      waypoints: /spp/waypoints
      surfaces: /ap/surfaces
      status: /ap/status
  pursuit:
    type: ocp.eval.Pursuit   # the mission's measures (docs/evaluation.md): <out>/pursuit.summary.yaml
    tasks: {evaluate: {rate_hz: 10}}
    ports: {uav: /sim/state, target: /target/truth, track: /tracker/target, measures: /eval/pursuit}
