# Experiment 5 of the paper (DOI 10.2514/1.29719, Fig. 9): the NMPC's way points through the
# flight computer in a 12 m/s mean wind with gusts to 20 m/s, the approach at five headings to
# the wind, 4 seeds each. A variant sets the simulator's wind and the wind the SR-ESMF and the
# NMPC are told together (12 m/s towards from_deg + 180).
#   ocp campaign campaigns/popup_waypoints.yaml
campaign: popup_waypoints
description: way points at 20 Hz, 12 m/s wind with gusts, five headings to the wind x 4 seeds
deployment: ../deployments/popup_avoidance_waypoints.yaml
matrix:
  seeds: {from: 1, count: 4}
  variants:
    - name: wind_from_240
      set: [components.sim.params.wind.from_deg=240, "components.esmf.params.wind_ned_mps=[6, 10.392304845413264, 0]",
            "components.nmpc.params.wind_ned_mps=[6, 10.392304845413264, 0]"]
    - name: wind_from_0
      set: [components.sim.params.wind.from_deg=0, "components.esmf.params.wind_ned_mps=[-12, 0, 0]",
            "components.nmpc.params.wind_ned_mps=[-12, 0, 0]"]
    - name: wind_from_90
      set: [components.sim.params.wind.from_deg=90, "components.esmf.params.wind_ned_mps=[0, -12, 0]",
            "components.nmpc.params.wind_ned_mps=[0, -12, 0]"]
    - name: wind_from_180
      set: [components.sim.params.wind.from_deg=180, "components.esmf.params.wind_ned_mps=[12, 0, 0]",
            "components.nmpc.params.wind_ned_mps=[12, 0, 0]"]
    - name: wind_from_300
      set: [components.sim.params.wind.from_deg=300, "components.esmf.params.wind_ned_mps=[-6, 10.392304845413264, 0]",
            "components.nmpc.params.wind_ned_mps=[-6, 10.392304845413264, 0]"]
criteria:
  - popup.min_clearance_m > 0
  - popup.min_box_clearance_m > 0
  - popup.boxes_holding == popup.boxes
  - popup.unflagged_holding == popup.unflagged
