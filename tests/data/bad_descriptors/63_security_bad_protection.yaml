deployment: secured
security: {dir: nowhere, protection: aes}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:38: error: security.protection: expected one of: encrypt, sign, none, found 'aes'
