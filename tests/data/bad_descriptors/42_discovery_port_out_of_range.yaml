deployment: bad_port
dds: {discovery_server: "127.0.0.1:70000"}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:25: error: dds.discovery_server: expected an IPv4 address with an optional port (10.0.0.2:11811), found '127.0.0.1:70000'
