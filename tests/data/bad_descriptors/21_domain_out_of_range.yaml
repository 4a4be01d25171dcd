deployment: domain_out_of_range
domain: 300
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:9: error: domain: expected an integer in [0, 232], found '300'
