# Experiment 1 of the paper (DOI 10.2514/1.29719, "Aircraft Model Estimation Using SR-SPF",
# Table 2): the SR-SPF estimates the 22 derivatives from deliberately wrong guesses over a
# 300 s flight of doublets; 15 seeds. Verdicts over the evaluator ocp.eval.Derivatives's
# summary (each derivative against the truth the simulator flies):
#   ocp campaign campaigns/aero_estimation.yaml
campaign: aero_estimation
description: the 22 derivatives of Table 2 inside 2 sigma, 15 seeds
deployment: ../deployments/aero_estimation.yaml
matrix:
  seeds: {from: 1, count: 15}
criteria:
  - aero.inside_2sigma >= 20                # the paper's verdict: at least 20 of 22 inside 2 sigma
  - aero.max_abs_normalized_error < 3       # no derivative the flight excites 3 sigma off
