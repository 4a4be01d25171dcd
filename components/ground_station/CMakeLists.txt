ocp_add_component(ocp_ground_station
  CORE timeline.cpp
  ADAPTER ground_station_component.cpp)

if(OCP_BUILD_TESTS)
  add_executable(ground_station_test test/timeline_test.cpp)
  target_link_libraries(ground_station_test PRIVATE ocp_ground_station_core GTest::gtest_main)
  ocp_set_warnings(ground_station_test)
  gtest_discover_tests(ground_station_test DISCOVERY_TIMEOUT 30)
endif()
