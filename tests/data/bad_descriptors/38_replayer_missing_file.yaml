deployment: broken
components:
  replay:
    type: ocp.recorder.Replayer
    tasks: {replay: {rate_hz: 100}}
    params: {file: no_such_recording.mcap}
# expect: {file}:6:13: error: components.replay.params.file: expected a readable MCAP file, found no_such_recording.mcap: offset 0: cannot open the file: No such file or directory
