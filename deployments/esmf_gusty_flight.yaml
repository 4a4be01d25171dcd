# The SR-ESMF in experiment 5's air (the paper's section "Pop-Up Obstacle Avoidance Using NMPC +
# SR-ESMF + SPP"): the bow-tie flight of esmf_waypoint_flight.yaml in a 12 m/s mean wind with
# 1-cosine gusts of 8 m/s (to 20 m/s) and bounded moderate Dryden turbulence. The filter is told
# the mean wind and covers what it is not told by its disturbance set (wind_cover: the gusts'
# bounds and the bounded turbulence's envelope; docs/algorithms.md). Set the simulator's
# turbulence_bounded to false for Gaussian turbulence: the guarantee's assumption broken on
# purpose, breakdowns are flagged and the set re-established from the sensors.
extends: esmf_waypoint_flight.yaml
deployment: esmf_gusty_flight
description: SR-ESMF in 12 m/s wind, 8 m/s gusts, bounded moderate turbulence, 3 min
components:
  sim:
    params:
      wind:
        speed_mps: 12
        from_deg: 240
        turbulence: moderate
        turbulence_bounded: true
        gusts:                       # 8 m/s each, from changing directions, 4 to 8 s long
          - {start_s: 15, duration_s: 6, amplitude_ned_mps: [8, 0, 0]}
          - {start_s: 40, duration_s: 4, amplitude_ned_mps: [0, -8, 0]}
          - {start_s: 70, duration_s: 8, amplitude_ned_mps: [-5.6, 5.6, 0]}
          - {start_s: 100, duration_s: 5, amplitude_ned_mps: [0, 7.5, 2.8]}
          - {start_s: 130, duration_s: 6, amplitude_ned_mps: [-8, 0, 0]}
          - {start_s: 160, duration_s: 4, amplitude_ned_mps: [5.6, 5.6, 0]}
  esmf:
    params:
      wind_ned_mps: [6.0, 10.392304845413264, 0]   # 12 m/s from 240 deg, the told mean wind
      sequential_blocks: false       # one intersection per report: tighter positions between fixes
      wind_cover:
        gust_mps: 8
        gust_rate_mps2: 6.3          # pi 8 / 4 s, the shortest gust
        turbulence: moderate
        min_altitude_m: 60
        max_altitude_m: 200
        min_airspeed_mps: 18
        max_airspeed_mps: 35
