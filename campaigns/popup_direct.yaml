# Experiment 4 of the paper (DOI 10.2514/1.29719, "Pop-Up Obstacle Avoidance Using NMPC + SR-ESMF
# + SPP"): the NMPC's surfaces passed through to the plant, 20 seeds. Each criterion is the
# paper's verdict over the evaluator ocp.eval.Popup's summary (docs/evaluation.md):
#   ocp campaign campaigns/popup_direct.yaml
campaign: popup_direct
description: direct surfaces, light bounded turbulence, 20 seeds
deployment: ../deployments/popup_avoidance.yaml
matrix:
  seeds: {from: 1, count: 20}
criteria:
  - popup.min_clearance_m > 0                        # the aircraft clears radius + half span at every step
  - popup.min_box_clearance_m > 0                    # so does the SR-ESMF's whole position set
  - popup.boxes_holding == popup.boxes               # and every set's box holds the truth
  - popup.unflagged_holding == popup.unflagged       # every unflagged ellipsoid too
  - popup.nmpc_contraction_violations == 0           # eq. (25) on every plan that says feasible
  - popup.recovery_s >= 0                            # the original track recovered
