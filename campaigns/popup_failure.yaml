# Experiment 4 with the aileron failure (the paper, DOI 10.2514/1.29719, Fig. 8): the SR-SPF's
# estimate of C_l_delta_a adapts the NMPC's model before the obstacle appears; 20 seeds.
#   ocp campaign campaigns/popup_failure.yaml
campaign: popup_failure
description: aileron failure, the NMPC's model adapted from the SR-SPF, 20 seeds
deployment: ../deployments/popup_avoidance_failure.yaml
matrix:
  seeds: {from: 1, count: 20}
criteria:
  - popup.min_clearance_m > 0
  - popup.min_box_clearance_m > 0
  - popup.boxes_holding == popup.boxes
  - popup.unflagged_holding == popup.unflagged
  - popup.nmpc_contraction_violations == 0
