deployment: unknown_top
clocks: {tick_hz: 100}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:1: error: clocks: expected one of the keys deployment, description, extends, domain, seed, clock, stop, health, dds, processes, components, control_topic, record, supervision, security, found the unknown key 'clocks'
