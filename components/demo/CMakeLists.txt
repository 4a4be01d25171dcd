ocp_add_component(ocp_demo
  CORE demo_blocks.cpp
  ADAPTER demo_component.cpp)

if(OCP_BUILD_TESTS)
  add_executable(demo_blocks_test test/demo_blocks_test.cpp test/demo_component_test.cpp)
  target_link_libraries(demo_blocks_test PRIVATE ocp_demo ocp_testing GTest::gtest_main)
  gtest_discover_tests(demo_blocks_test DISCOVERY_TIMEOUT 30)
endif()
