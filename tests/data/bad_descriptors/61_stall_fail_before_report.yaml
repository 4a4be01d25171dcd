deployment: stall_order
supervision: {stall_report_s: 5, stall_fail_s: 3}
components:
  plant: {type: ocp.demo.FirstOrderPlant, tasks: {step: {rate_hz: 100}}, ports: {command: /c, measurement: /m}}
# expect: {file}:2:14: error: supervision.stall_fail_s: expected at least stall_report_s (5.000000), found 3.000000
