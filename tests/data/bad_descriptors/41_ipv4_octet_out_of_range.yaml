deployment: bad_octet
dds:
  initial_peers: [127.0.0.1, 999.1.1.1]
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:3:30: error: dds.initial_peers: expected an IPv4 address (127.0.0.1), found '999.1.1.1'
