components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:1:1: error: deployment: expected the deployment's name (key 'deployment'), found nothing
