# The paper's experiment 1: state and aerodynamic model estimation with the SR-SPF. The SeaScan
# flies the bow-tie of waypoint_flight (5 min, light turbulence) with doublets for excitation;
# the SR-SPF at 20 Hz estimates the 12 states and the 22 Table 2 derivatives (the primary
# approach) from the sensor report and the commanded surfaces, and a second instance runs the
# two-step method's online part (six raw coefficients, least-squares fit at the end). Neither
# knows the simulator's truth: their initial guesses are set below, deliberately off.
extends: waypoint_flight.yaml
deployment: aero_estimation
description: experiment 1, SR-SPF aero estimation on the bow-tie flight
processes:
  aircraft: [sim]
  avionics: [autopilot, aero]
  payload: [spf, two_step]
components:
  sim:
    params:
      wind: {speed_mps: 0, turbulence: light}
  autopilot:
    params:
      excitation: {start_s: 5, spacing_s: 4, pulse_s: 0.25, elevator_deg: 3, aileron_deg: 5, rudder_deg: 5}
  spf:
    type: ocp.sr_spf.AircraftAero
    tasks: {step: {rate_hz: 20}}
    params:
      prior:                       # guesses: the paper's values off by 20-40 %
        C_D_alpha: 0.12
        C_D_delta_e: 0.13
        C_Y_beta: -0.4
        C_Y_r: 0.08
        C_Y_p: -0.06
        C_Y_delta_r: -0.11
        C_L_alpha: 4.0
        C_L_q: 0.9
        C_L_delta_f: 0.35
        C_l_beta: -0.09
        C_l_r: 0.11
        C_l_p: -0.45
        C_l_delta_r: -0.013
        C_l_delta_a: 0.32
        C_m_alpha: -1.3
        C_m_q: -3.6
        C_m_delta_e: 0.8
        C_n_beta: 0.045
        C_n_r: -0.024
        C_n_p: -0.03
        C_n_delta_r: 0.034
        C_n_delta_a: -0.017
      prior_sigma_fraction: 0.3
      plant_step_s: 0.01           # the simulator's step: its input timing reproduced exactly
      input_delay_s: 0
      process:                     # docs/results.md, "Tuning"
        airspeed_mps2: 2.1             # V, alpha, beta: light Dryden turbulence at 100 m and
        flow_angle_radps: 0.12         # 25 m/s, its rms change per 0.05 s step / V / step
        body_rate_radps2: 0.3          # p, q, r: turbulence
        derivative_fraction_per_sqrt_s: 0.02   # every derivative's walk; the change detector
                                               # releases the control ones when a failure moves them
      wind: {estimate: true}       # the ground track carries the turbulence: wind states
    ports: {sensors: /sim/sensors, surfaces: /ap/surfaces, estimate: /spf/estimate}
  two_step:
    type: ocp.sr_spf.TwoStep
    tasks: {step: {rate_hz: 20}}
    params:
      plant_step_s: 0.01
      input_delay_s: 0
      process: {flow_angle_radps: 0.15}   # turbulence's alpha and beta (components/sr_spf/AERO.md)
      # coefficient_per_sqrt_s 0.3 and smoother_lag_s 1 (the defaults): step 1 smoothed
    ports: {sensors: /sim/sensors, surfaces: /ap/surfaces, estimate: /two_step/estimate}
  aero:
    type: ocp.eval.Derivatives   # the derivatives against the truth (docs/evaluation.md): <out>/aero.summary.yaml, aero.derivatives.md
    tasks: {evaluate: {rate_hz: 1}}
    ports: {estimate: /spf/estimate, measures: /eval/derivatives}
