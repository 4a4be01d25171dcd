# Integration tests: the `ocp` executable run as a user runs it, in real processes.
function(ocp_add_exe_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    OCP_EXE="$<TARGET_FILE:ocp>"
    OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} ocp)
  ocp_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
endfunction()

ocp_add_exe_test(cli_test)
ocp_add_exe_test(distributed_test)
