deployment: rec_missing_dir
stop: {after_s: 1}
record: {topics: ["*"], file: no_such_dir/run.mcap}
components:
  plant: {type: ocp.demo.FirstOrderPlant, ports: {command: /c, measurement: /m}}
# expect: {file}:3:9: error: components.recorder.params.file: expected a file in an existing directory, found 'no_such_dir/run.mcap' (no directory 'no_such_dir')
