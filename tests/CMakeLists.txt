# Integration tests: the `ocp` executable run as a user runs it.
add_executable(cli_test cli_test.cpp)
target_link_libraries(cli_test PRIVATE GTest::gtest_main)
target_compile_definitions(cli_test PRIVATE
  OCP_EXE="$<TARGET_FILE:ocp>"
  OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cli_test ocp)
ocp_set_warnings(cli_test)
gtest_discover_tests(cli_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)

add_executable(distributed_test distributed_test.cpp)
target_link_libraries(distributed_test PRIVATE GTest::gtest_main)
target_compile_definitions(distributed_test PRIVATE
  OCP_EXE="$<TARGET_FILE:ocp>"
  OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(distributed_test ocp)
ocp_set_warnings(distributed_test)
gtest_discover_tests(distributed_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
