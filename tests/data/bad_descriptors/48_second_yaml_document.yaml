deployment: two_documents
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
---
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c2, measurement: /m2}}
# expect: {file}:5:1: error: expected one YAML document, found a second one (after ---)
