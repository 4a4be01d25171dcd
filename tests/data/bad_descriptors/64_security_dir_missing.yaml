deployment: secured
security: {dir: no_such_security_dir}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:2:17: error: security.dir: expected a directory made by `ocp security init`; run `ocp security init {file}` to make them, found no directory no_such_security_dir
