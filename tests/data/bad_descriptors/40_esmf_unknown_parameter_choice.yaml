deployment: broken
components:
  esmf:
    type: ocp.sr_esmf.SrEsmf
    tasks: {step: {rate_hz: 20}}
    params: {parameter_choice: determinant}
    ports: {sensors: /sim/sensors, surfaces: /sim/surfaces, set: /esmf/set}
# expect: {file}:6:32: error: components.esmf.params.parameter_choice: expected one of: trace, volume, found 'determinant'
