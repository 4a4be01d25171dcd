deployment: broken
record: {file: run.mcap, compression: zstd}
components:
  plant:
    type: ocp.demo.FirstOrderPlant
    ports: {command: /demo/command, measurement: /demo/measurement}
# expect: {file}:2:9: error: record.topics: expected a list of topic globs, found nothing
