# The paper's experiment 2: aerodynamic model estimation during a failure. The same flight as
# aero_estimation; at t = 152 s the aileron signal given to the SR-SPF is halved (how the paper
# reported a 50 % aileron failure to the estimator), so C_l_delta_a should double. The variant
# with a true 50 % loss of effectiveness in the simulator (C_l_delta_a should halve) is
# `--set components.sim.params.failures=[{at_s: 152, channel: aileron, kind: effectiveness, value: 0.5}]
#  --set components.spf.params.input_fault.at_s=-1`.
extends: aero_estimation.yaml
deployment: aileron_failure
description: experiment 2, a 50 % aileron failure reported to the SR-SPF at 152 s
components:
  spf:
    params:
      input_fault: {at_s: 152, aileron_scale: 0.5}
  aero:
    params:
      truth: {C_l_delta_a: 0.822}   # judged at the end: the halved signal makes 0.411 / 0.5 the model's value
  failure:
    type: ocp.eval.Settling      # how soon C_l_delta_a settles (docs/evaluation.md): <out>/failure.summary.yaml
    tasks: {evaluate: {rate_hz: 1}}
    params: {derivative: C_l_delta_a, channel: aileron, failure_at_s: 152, expected: 0.822}
    ports: {estimate: /spf/estimate, command: /ap/surfaces, measures: /eval/failure}
processes:
  aircraft: [sim]
  avionics: [autopilot, aero, failure]
  payload: [spf, two_step]
