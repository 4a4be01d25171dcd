# Pop-up obstacle avoidance with NMPC + SR-ESMF + SPP (the paper, DOI 10.2514/1.29719,
# experiment 4 "Pop-Up Obstacle Avoidance Using NMPC + SR-ESMF + SPP", Figs. 7-8): the SeaScan
# flies north at 25 m/s and 100 m in light bounded turbulence; at 20 s the ground station
# places a 30 m cylinder 200 m ahead of it. The SPP (5 Hz) plans the streamline round it to a
# goal 3 km north on the original track; the NMPC (20 Hz, 20 steps of 0.4 s) tracks that path
# with the obstacle enlarged by the SR-ESMF set's position support and half the span, and its
# first input goes to the flight computer's pass-through (the paper's HIL case). Without the
# NMPC's commands the flight computer flies its own way points north (its pass-through
# timeout).
deployment: popup_avoidance
description: NMPC + SR-ESMF + SPP avoid a 30 m pop-up obstacle 200 m ahead, direct surfaces, light turbulence
domain: 0
seed: 1
clock: {mode: lockstep, tick_hz: 100, speed: max}
stop: {after_s: 75}

processes:
  aircraft: [sim]
  avionics: [autopilot, ground, popup]
  payload: [esmf, spp, nmpc]

components:
  sim:
    type: ocp.aircraft_sim.Aircraft
    tasks: {step: {rate_hz: 100}}
    params:
      initial: {airspeed_mps: 25, altitude_m: 100, heading_deg: 0}
      sensors: {bounded: true}
      report_rate_hz: 20
      wind: {speed_mps: 0, turbulence: light, turbulence_bounded: true}
    ports:
      command: /ap/surfaces
      state: /sim/state
      sensors: /sim/sensors
      surfaces: /sim/surfaces
  autopilot:
    type: ocp.flight_computer.FlightComputer
    tasks: {control: {rate_hz: 50}}
    params:
      mode: waypoints
      altitude_m: 100
      airspeed_mps: 25
      waypoints: [{north_m: 3000, east_m: 0}]
    ports:
      state: /sim/state
      sensors: /sim/sensors
      payload_surfaces: /nmpc/command
      surfaces: /ap/surfaces
      status: /ap/status
  ground:
    type: ocp.ground_station.GroundStation
    tasks: {step: {rate_hz: 10}}
    params:
      timeline:
        - {at_s: 20, command: popup_obstacle, distance_ahead_m: 200, radius_m: 30, id: 1}
    ports:
      uav: /sim/state
      commands: /ground/commands
      obstacles: /ground/obstacles
  esmf:
    type: ocp.sr_esmf.SrEsmf
    tasks: {step: {rate_hz: 20}}
    params:
      parameter_choice: trace
      sequential_blocks: false       # one intersection per report: tighter positions between fixes
      wind_cover: {turbulence: light, min_altitude_m: 60, max_altitude_m: 200, min_airspeed_mps: 18, max_airspeed_mps: 35}
    ports:
      sensors: /sim/sensors
      surfaces: /sim/surfaces
      set: /esmf/set
  spp:
    type: ocp.spp.Spp
    tasks: {plan: {rate_hz: 5}, guide: {rate_hz: 10}}
    params:
      mode: goal
      goal: {north_m: 3000, east_m: 0}
      min_turn_radius_m: 70
      safety_margin_m: 10
      integration_max_step_m: 40     # the plan reaches 3 km: longer steps where it runs straight
      altitude_m: 100
    ports:
      state: /sim/state
      sensors: /sim/sensors
      obstacles: /ground/obstacles
      path: /spp/path
      waypoints: /spp/waypoints
      options: /spp/options
  nmpc:
    type: ocp.ctl.Nmpc
    tasks: {control: {rate_hz: 20}}
    params:
      horizon: 20
      step_s: 0.4
      altitude_m: 100
      airspeed_mps: 25
      track: {north_m: 0, east_m: 0, heading_deg: 0}   # the original track, flown again after the obstacle
    ports:
      set: /esmf/set
      path: /spp/path
      obstacles: /ground/obstacles
      applied: /sim/surfaces
      command: /nmpc/command
      predicted: /nmpc/predicted
      status: /nmpc/status
  popup:
    type: ocp.eval.Popup   # the mission's measures (docs/evaluation.md): <out>/popup.summary.yaml
    tasks: {evaluate: {rate_hz: 10}}
    params:
      track: {north_m: 0, east_m: 0, heading_deg: 0}
    ports:
      state: /sim/state
      obstacles: /ground/obstacles
      set: /esmf/set
      command: /ap/surfaces
      nmpc_status: /nmpc/status
      measures: /eval/popup
