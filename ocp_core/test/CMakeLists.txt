add_executable(ocp_core_test
  config_test.cpp
  idl_cdr_test.cpp
  lockstep_test.cpp
  port_test.cpp
  test_components.cpp)
target_link_libraries(ocp_core_test PRIVATE ocp_core GTest::gtest_main)
ocp_link_components(ocp_core_test)
target_compile_definitions(ocp_core_test PRIVATE
  OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ocp_set_warnings(ocp_core_test)
gtest_discover_tests(ocp_core_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
