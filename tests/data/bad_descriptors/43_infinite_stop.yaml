deployment: infinite_stop
stop: {after_s: .inf}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:17: error: stop.after_s: expected a positive number, found '.inf'
