# sim/wind: wind field for the simulator (steady + 1-cosine gusts + MIL-F-8785C Dryden
# turbulence); middleware-free: Eigen and std only.
#
# Targets:
#   ocp_wind    static library; include as "sim/wind/wind_model.hpp"
#   wind_test   GoogleTest executable (when tests are enabled)
#
# Works both from the top-level build (sim/CMakeLists.txt) and from a scratch top-level project;
# dependencies are only looked up when the parent has not found them already.

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()

include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
add_library(ocp_wind STATIC wind_model.cpp)
add_library(ocp::wind ALIAS ocp_wind)
# The repository root, so that includes read "sim/wind/...".
target_include_directories(ocp_wind PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(ocp_wind PUBLIC Eigen3::Eigen)
target_compile_features(ocp_wind PUBLIC cxx_std_17)
set_target_properties(ocp_wind PROPERTIES POSITION_INDEPENDENT_CODE ON)

ocp_standalone_warnings(ocp_wind)

# Tests: built unless the top-level project switched them off (OCP_BUILD_TESTS) or CTest's
# BUILD_TESTING is off.
ocp_standalone_tests_enabled(_ocp_wind_tests)

if(_ocp_wind_tests)
  # The test also flies the wind through the aircraft model (sim/aircraft).
  if(NOT TARGET ocp_aircraft)
    add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../aircraft ${CMAKE_CURRENT_BINARY_DIR}/aircraft)
  endif()
  add_executable(wind_test test/wind_test.cpp)
  target_link_libraries(wind_test PRIVATE ocp_wind ocp_aircraft GTest::gtest_main)
  ocp_standalone_warnings(wind_test)
  gtest_discover_tests(wind_test DISCOVERY_TIMEOUT 60)
endif()
