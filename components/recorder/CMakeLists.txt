# components/recorder: ocp.io.Recorder and ocp.io.Replayer (README.md), thin adapters over the
# MCAP writer and reader of ocp_core (ocp_mcap) and the framework's serialized ports.
ocp_add_component(ocp_recorder
  ADAPTER recorder_component.cpp replayer_component.cpp)
target_link_libraries(ocp_recorder PUBLIC ocp_mcap)
