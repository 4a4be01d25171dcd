# Writes MCAP messages until killed: McapRecovery.SigkilledWriterLosesAtMostItsOpenChunk.
add_executable(mcap_crash_writer mcap_crash_writer.cpp)
target_link_libraries(mcap_crash_writer PRIVATE ocp_mcap)
ocp_set_warnings(mcap_crash_writer)

add_executable(ocp_core_test
  config_test.cpp
  idl_cdr_test.cpp
  lockstep_test.cpp
  mcap_test.cpp
  port_test.cpp
  test_components.cpp)
target_link_libraries(ocp_core_test PRIVATE ocp_core GTest::gtest_main)
ocp_link_components(ocp_core_test)
# The node cross-check of the MCAP files (tests/mcap_js) is skipped when node is missing.
find_program(OCP_NODE_EXECUTABLE node)
if(NOT OCP_NODE_EXECUTABLE)
  set(OCP_NODE_EXECUTABLE "")
endif()
target_compile_definitions(ocp_core_test PRIVATE
  OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OCP_NODE_EXECUTABLE="${OCP_NODE_EXECUTABLE}"
  OCP_MCAP_CRASH_WRITER="$<TARGET_FILE:mcap_crash_writer>")
add_dependencies(ocp_core_test mcap_crash_writer)
ocp_set_warnings(ocp_core_test)
# A test that calls GTEST_SKIP (the node cross-check without node) shows as skipped in CTest.
gtest_discover_tests(ocp_core_test DISCOVERY_TIMEOUT 30
  PROPERTIES TIMEOUT ${OCP_TIMEOUT_120} SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
