deployment: bad_peer
dds:
  interfaces: [127.0.0.1]
  initial_peers: [127.0.0.1, vehicle.local]
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:4:30: error: dds.initial_peers: expected an IPv4 address (127.0.0.1), found 'vehicle.local'
