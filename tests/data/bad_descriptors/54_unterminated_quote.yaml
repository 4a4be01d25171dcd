deployment: "unterminated
clock: {mode: lockstep}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:1:13: error: expected a closing quote, found a quoted string that runs to the end of the file
