# Pop-up obstacle avoidance, the paper's flight case (experiment 5, DOI 10.2514/1.29719, Fig. 9):
# the NMPC's predicted positions go to the flight computer's external mode as way points at
# 20 Hz, in a 12 m/s mean wind with gusts to 20 m/s. The approach is north; its heading against
# the wind is the one parameter components.sim.params.wind.from_deg, with the wind the SR-ESMF
# and the NMPC are told (wind_ned_mps) set to match.
extends: popup_avoidance.yaml
deployment: popup_avoidance_waypoints
description: NMPC way points at 20 Hz through the flight computer, 12 m/s wind, gusts to 20 m/s
components:
  sim:
    params:
      wind:
        speed_mps: 12
        from_deg: 240
        turbulence: light
        turbulence_bounded: true
        gusts:
          - {start_s: 22, duration_s: 6, amplitude_ned_mps: [5.6, -5.6, 0]}
          - {start_s: 34, duration_s: 5, amplitude_ned_mps: [0, 8, 0]}
  ground:
    params:
      placement_direction: course    # 200 m ahead along the track (the heading crabs in the wind)
  autopilot:
    params:
      mode: external
    ports:
      waypoints: /nmpc/waypoints
  esmf:
    params:
      wind_ned_mps: [6.0, 10.392304845413264, 0]   # 12 m/s from 240 deg
      wind_cover: {gust_mps: 8, gust_rate_mps2: 5.0, turbulence: light, min_altitude_m: 60, max_altitude_m: 200, min_airspeed_mps: 18, max_airspeed_mps: 35}
  nmpc:
    params:
      output: waypoints
      extra_margin_m: 35             # the flight computer's tracking error of the plan in the gusts (tailwind: 37 m/s over ground)
      waypoint_stride: 10            # way points 4 s apart: beyond the flight computer's 30 m acceptance radius
      wind_ned_mps: [6.0, 10.392304845413264, 0]
    ports:
      waypoints: /nmpc/waypoints
