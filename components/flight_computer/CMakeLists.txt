# components/flight_computer: the SE555 autopilot analog (README.md).
#
# Targets:
#   ocp_flight_computer_core  static library, middleware-free (std, Eigen, and the shared state and
#                             input definitions of sim/aircraft's ocp_aircraft)
#   flight_computer_test      GoogleTest executable, closed loop with the real model (when tests
#                             are enabled)
#
# Works from the top-level build (where sim/ is added after components/: the target names are
# resolved at generate time) and from a scratch top-level project, which may add sim/aircraft
# itself or leave it to this file.

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
# The top-level project defines ocp_add_component and adds sim/aircraft later; a scratch project
# without it gets the aircraft library from here (without the aircraft's own tests, which are
# that folder's business).
if(NOT TARGET ocp_aircraft AND NOT COMMAND ocp_add_component)
  if(DEFINED BUILD_TESTING)
    set(_ocp_fc_saved_build_testing ${BUILD_TESTING})
  endif()
  set(BUILD_TESTING OFF)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../../sim/aircraft
                   ${CMAKE_CURRENT_BINARY_DIR}/sim_aircraft)
  if(DEFINED _ocp_fc_saved_build_testing)
    set(BUILD_TESTING ${_ocp_fc_saved_build_testing})
    unset(_ocp_fc_saved_build_testing)
  else()
    unset(BUILD_TESTING)
  endif()
endif()

include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
add_library(ocp_flight_computer_core STATIC flight_computer.cpp)
target_include_directories(ocp_flight_computer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ocp_flight_computer_core PUBLIC ocp_aircraft Eigen3::Eigen)
target_compile_features(ocp_flight_computer_core PUBLIC cxx_std_17)
set_target_properties(ocp_flight_computer_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

ocp_standalone_warnings(ocp_flight_computer_core)

ocp_standalone_tests_enabled(_ocp_fc_tests)

if(_ocp_fc_tests)
  add_executable(flight_computer_test test/flight_computer_test.cpp)
  target_link_libraries(flight_computer_test PRIVATE ocp_flight_computer_core ocp_aircraft
                        GTest::gtest_main)
  ocp_standalone_warnings(flight_computer_test)
  gtest_discover_tests(flight_computer_test DISCOVERY_TIMEOUT 60)
endif()

# The DDS adapter, in the top-level build only.
if(COMMAND ocp_add_component)
  ocp_add_component(ocp_flight_computer ADAPTER flight_computer_component.cpp)
  target_link_libraries(ocp_flight_computer PUBLIC ocp_flight_computer_core)
endif()
