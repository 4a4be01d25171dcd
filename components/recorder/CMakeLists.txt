# components/recorder: ocp.recorder.Recorder and ocp.recorder.Replayer (README.md), thin adapters
# over the framework's MCAP writer and reader (ocp_mcap) and its serialized ports.
ocp_add_component(ocp_recorder
  ADAPTER recorder_component.cpp replayer_component.cpp
  LIBS ocp_mcap)
