ocp_add_component(ocp_aircraft_sim
  CORE aircraft_sim.cpp
  ADAPTER aircraft_sim_component.cpp
  LIBS ocp_aircraft ocp_wind ocp_actuators ocp_sensors)

if(OCP_BUILD_TESTS)
  add_executable(aircraft_sim_test test/aircraft_sim_test.cpp)
  target_link_libraries(aircraft_sim_test PRIVATE ocp_aircraft_sim_core GTest::gtest_main)
  ocp_set_warnings(aircraft_sim_test)
  gtest_discover_tests(aircraft_sim_test DISCOVERY_TIMEOUT 30)
endif()
