# sim/sensors: the SeaScan sensor suite simulated from the aircraft model's truth
# (middleware-free: Eigen, std; the aircraft model library).
#
# Targets:
#   ocp_sensors   static library; include as "sim/sensors/sensor_suite.hpp" (noise.hpp and
#                 sensor_schedule.hpp are the header-only noise and schedule parts, also used by
#                 sim/target)
#   sensors_test  GoogleTest executable (when tests are enabled)
#
# Works both from the top-level build (after add_subdirectory(aircraft) in sim/CMakeLists.txt)
# and from a scratch top-level project (then it adds ../aircraft itself); dependencies are only
# looked up when the parent has not found them already.

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
if(NOT TARGET ocp_aircraft)
  # The library only (a function scope, so OCP_BUILD_TESTS is switched off for that folder alone):
  # the aircraft folder's tests belong to its own build.
  function(_ocp_sensors_add_aircraft)
    set(OCP_BUILD_TESTS OFF)
    add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../aircraft ${CMAKE_CURRENT_BINARY_DIR}/_aircraft)
  endfunction()
  _ocp_sensors_add_aircraft()
endif()

include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
add_library(ocp_sensors STATIC
  sensor_suite.cpp
)
add_library(ocp::sensors ALIAS ocp_sensors)
# The repository root, so that includes read "sim/sensors/...".
target_include_directories(ocp_sensors PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(ocp_sensors PUBLIC ocp_aircraft Eigen3::Eigen)
target_compile_features(ocp_sensors PUBLIC cxx_std_17)
set_target_properties(ocp_sensors PROPERTIES POSITION_INDEPENDENT_CODE ON)

ocp_standalone_warnings(ocp_sensors)

# Tests: built unless the top-level project switched them off (OCP_BUILD_TESTS) or CTest's
# BUILD_TESTING is off.
ocp_standalone_tests_enabled(_ocp_sensors_tests)

if(_ocp_sensors_tests)
  add_executable(sensors_test
    test/sensors_test.cpp
  )
  target_link_libraries(sensors_test PRIVATE ocp_sensors GTest::gtest_main)
  ocp_standalone_warnings(sensors_test)
  gtest_discover_tests(sensors_test DISCOVERY_TIMEOUT 60)
endif()
