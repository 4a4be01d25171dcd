deployment: broken
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}
# expect: {file}:5:1: error: expected valid YAML, found a syntax error (end of map flow not found)
