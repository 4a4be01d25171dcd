# Experiment 3 of the paper (DOI 10.2514/1.29719, "Target Tracking and Pursuit Using SR-SPF and
# SPP"): the SR-SPF tracks a moving ground target from bearing measurements and the SPP flies
# the UAV to two rendezvous, 20 seeds. Verdicts over the evaluator ocp.eval.Pursuit's summary:
#   ocp campaign campaigns/pursuit.yaml
campaign: pursuit
description: two rendezvous with a moving target, 20 seeds
deployment: ../deployments/target_pursuit.yaml
matrix:
  seeds: {from: 1, count: 20}
criteria:
  - pursuit.passes >= 2              # both rendezvous within the mission's time
  - pursuit.pass1_miss_m <= 3        # each pass within 3 m
  - pursuit.pass2_miss_m <= 3
  - pursuit.nees_mean < 2.4          # the track's covariance honest (2 when consistent)
