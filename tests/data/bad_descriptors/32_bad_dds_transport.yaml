deployment: bad_transport
dds: {transport: tcp}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:18: error: dds.transport: expected one of: shm, udp, both, found 'tcp'
