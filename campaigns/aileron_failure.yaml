# Experiment 2 of the paper (DOI 10.2514/1.29719, "Aircraft Model Estimation During Failure"):
# an aileron failure during the estimation flight, at three times, reported to the SR-SPF as a
# halved signal (C_l_delta_a should double to 0.822) or flown as a true 50 % loss of
# effectiveness (it should halve to 0.2055); 3 seeds each. Verdicts over the evaluator
# ocp.eval.Settling's summary: within 10 % 3 s after the aileron's first activity after the
# failure, and inside that band for at least 98 % of the estimates after that.
#   ocp campaign campaigns/aileron_failure.yaml
campaign: aileron_failure
description: aileron failures at 58, 152 and 233 s, signal halved or a true 50 % loss, 3 seeds each
deployment: ../deployments/aileron_failure.yaml
matrix:
  seeds: {from: 1, count: 3}
  variants:
    - {name: signal_58, set: [components.spf.params.input_fault.at_s=58, components.failure.params.failure_at_s=58]}
    - {name: signal_152, set: []}
    - {name: signal_233, set: [components.spf.params.input_fault.at_s=233, components.failure.params.failure_at_s=233]}
    - name: loss_58
      set: ["components.sim.params.failures=[{at_s: 58, channel: aileron, kind: effectiveness, value: 0.5}]",
            components.spf.params.input_fault.at_s=-1, components.failure.params.failure_at_s=58,
            components.failure.params.expected=0.2055, components.aero.params.truth.C_l_delta_a=0.2055]
    - name: loss_152
      set: ["components.sim.params.failures=[{at_s: 152, channel: aileron, kind: effectiveness, value: 0.5}]",
            components.spf.params.input_fault.at_s=-1, components.failure.params.expected=0.2055,
            components.aero.params.truth.C_l_delta_a=0.2055]
    - name: loss_233
      set: ["components.sim.params.failures=[{at_s: 233, channel: aileron, kind: effectiveness, value: 0.5}]",
            components.spf.params.input_fault.at_s=-1, components.failure.params.failure_at_s=233,
            components.failure.params.expected=0.2055, components.aero.params.truth.C_l_delta_a=0.2055]
criteria:
  - failure.in_band_at_settle == 1       # within 10 % 3 s after the first activity
  - failure.fraction_in_band >= 0.98     # and in the band after that
