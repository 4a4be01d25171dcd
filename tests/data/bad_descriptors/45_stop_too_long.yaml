deployment: stop_too_long
stop: {after_s: 1e308}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:17: error: stop.after_s: expected a positive number up to 1e9 (s), found '1e308'
