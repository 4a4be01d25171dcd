# sim/target: the pursuit target (piecewise-constant velocity) and its range-bearing sensor
# (middleware-free: Eigen, std; the noise and schedule headers of sim/sensors).
#
# Targets:
#   ocp_target   static library; include as "sim/target/target.hpp" (target_model.hpp is the
#                header-only model and measurement function the tracker reuses)
#   target_test  GoogleTest executable (when tests are enabled)
#
# Works both from the top-level build (after add_subdirectory(sensors) in sim/CMakeLists.txt) and
# from a scratch top-level project (then it adds ../sensors itself); dependencies are only looked
# up when the parent has not found them already.

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
if(NOT TARGET ocp_sensors)
  # The library only (a function scope, so OCP_BUILD_TESTS is switched off for that folder alone).
  function(_ocp_target_add_sensors)
    set(OCP_BUILD_TESTS OFF)
    add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../sensors ${CMAKE_CURRENT_BINARY_DIR}/_sensors)
  endfunction()
  _ocp_target_add_sensors()
endif()

include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
add_library(ocp_target STATIC
  target.cpp
)
add_library(ocp::target ALIAS ocp_target)
# The repository root, so that includes read "sim/target/...".
target_include_directories(ocp_target PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(ocp_target PUBLIC ocp_sensors Eigen3::Eigen)
target_compile_features(ocp_target PUBLIC cxx_std_17)
set_target_properties(ocp_target PROPERTIES POSITION_INDEPENDENT_CODE ON)

ocp_standalone_warnings(ocp_target)

# Tests: built unless the top-level project switched them off (OCP_BUILD_TESTS) or CTest's
# BUILD_TESTING is off.
ocp_standalone_tests_enabled(_ocp_target_tests)

if(_ocp_target_tests)
  add_executable(target_test
    test/target_test.cpp
  )
  target_link_libraries(target_test PRIVATE ocp_target GTest::gtest_main)
  ocp_standalone_warnings(target_test)
  gtest_discover_tests(target_test DISCOVERY_TIMEOUT 60)
endif()
