# components/recorder: ocp.recorder.Recorder and ocp.recorder.Replayer (README.md), thin adapters
# over the framework's MCAP writer and reader (ocp_mcap) and its serialized ports.
ocp_add_component(ocp_recorder
  ADAPTER recorder_component.cpp replayer_component.cpp
  LIBS ocp_mcap
  TESTS test/recorder_component_test.cpp)
if(OCP_BUILD_TESTS)
  target_compile_definitions(recorder_component_test PRIVATE OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
