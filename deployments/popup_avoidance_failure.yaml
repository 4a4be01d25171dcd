# Pop-up obstacle avoidance after an aileron failure (the paper, DOI 10.2514/1.29719, Fig. 7):
# a true 50 % loss of aileron effectiveness at 20 s, 60 s before the pop-up. Until 75 s the
# flight computer flies the track itself with doublets on every channel (as in experiment 1)
# and the SR-SPF, started from the identified model (Table 2), learns the failure at the next
# aileron doublet (experiment 2); from 75 s the NMPC flies, its model taking the SR-SPF's
# C_l_delta_a and C_n_delta_a (adapt_derivatives). At 80 s the ground station places the 30 m
# cylinder 200 m ahead. `--set components.nmpc.params.adapt_derivatives=[]` flies the same
# mission with the NMPC's model left at the healthy aircraft.
extends: popup_avoidance.yaml
deployment: popup_avoidance_failure
description: pop-up avoidance 60 s after a 50 % aileron effectiveness loss, the NMPC's model adapted from the SR-SPF
stop: {after_s: 135}
control_topic: /ground/commands

processes:
  aircraft: [sim]
  avionics: [autopilot, ground, popup]
  payload: [esmf, spf, spp, nmpc]

components:
  sim:
    params:
      failures: [{at_s: 20, channel: aileron, kind: effectiveness, value: 0.5}]
  autopilot:
    params:
      excitation: {start_s: 5, spacing_s: 4, pulse_s: 0.25, elevator_deg: 3, aileron_deg: 5, rudder_deg: 5}
  ground:
    params:
      timeline:
        - {at_s: 75, command: start_component, target: nmpc}
        - {at_s: 80, command: popup_obstacle, distance_ahead_m: 200, radius_m: 30, id: 1}
  spf:
    type: ocp.sr_spf.AircraftAero
    tasks: {step: {rate_hz: 20}}
    params:
      prior_sigma_fraction: 0.05   # the model identified before the flight (Table 2)
      plant_step_s: 0.01
      input_delay_s: 0
      process:                     # as in experiment 1 (docs/results.md, "Tuning")
        airspeed_mps2: 2.1
        flow_angle_radps: 0.12
        body_rate_radps2: 0.3
        derivative_fraction_per_sqrt_s: 0.02
      wind: {estimate: true}
    ports: {sensors: /sim/sensors, surfaces: /ap/surfaces, estimate: /spf/estimate}
  nmpc:
    enabled: false
    params:
      adapt_derivatives: [C_l_delta_a, C_n_delta_a]
    ports:
      derivatives: /spf/estimate
