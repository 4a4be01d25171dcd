deployment: secured
security: {protection: encrypt, key: ca.pem}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:33: error: security.key: expected one of the keys dir, protection, found the unknown key 'key'
# expect: {file}:2:11: error: security.dir: expected the directory `ocp security init` writes (certificates and permissions), found nothing
