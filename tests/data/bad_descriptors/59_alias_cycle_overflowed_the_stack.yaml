deployment: alias_cycle
components:
  plant: &p {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}, again: *p}
# expect: {file}:3:10: error: expected aliases to nodes outside their own anchor, found an alias inside the node it names (a cycle)
