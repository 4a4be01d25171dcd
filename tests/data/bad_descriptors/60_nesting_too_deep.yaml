deployment: deep
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}, params: {x: [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]}}
# expect: {file}:3:154: error: expected at most 64 levels of nesting, found more
