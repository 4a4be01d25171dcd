deployment: infinite_prior
components:
  spf:
    type: ocp.sr_spf.AircraftAero
    tasks: {step: {rate_hz: 20}}
    params: {prior: {C_l_p: .inf}}
    ports: {sensors: /sim/sensors, surfaces: /ap/surfaces, estimate: /spf/estimate}
# expect: {file}:6:29: error: components.spf.params.prior.C_l_p: expected a finite number, found '.inf'
