deployment: match_forever
dds: {match_timeout_s: 1e300}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:24: error: dds.match_timeout_s: expected a number in [0.001, 3600], found '1e300'
