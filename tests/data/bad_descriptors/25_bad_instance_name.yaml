deployment: bad_instance_name
components:
  Plant-1: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:3:3: error: components.Plant-1: expected a lower_snake_case instance name, found 'Plant-1'
