# components/sr_esmf: the square-root extended set-membership filter (README.md).
#
# Targets:
#   ocp_sr_esmf_core  static library, middleware-free (std, Eigen, Boost.Interval through
#                     sim/aircraft, sim/sensors, and the SR-SPF's measurement-row layout through
#                     ocp_sr_spf_aero): the generic SrEsmf, its kernels, the interval remainder
#                     bounds and the aircraft model adapter
#   sr_esmf_test      GoogleTest executable (unless OCP_BUILD_TESTS or BUILD_TESTING is off)
#   esmf_bench        Google Benchmark executable (only when the benchmark package is found and
#                     OCP_BUILD_BENCH is not off)
#
# Works from the top-level build (sim/ is added before components/, and components/sr_spf before
# this folder, so ocp_aircraft, ocp_sensors and ocp_sr_spf_aero exist) and from a scratch
# top-level project, where this file adds sim/sensors (and through it sim/aircraft) and
# components/sr_spf/aero.cmake itself, without their tests.

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
if(NOT TARGET ocp_sensors)
  # A function scope, so the tests are switched off for that folder alone.
  function(_ocp_sr_esmf_add_sensors)
    set(OCP_BUILD_TESTS OFF)
    add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../../sim/sensors
                     ${CMAKE_CURRENT_BINARY_DIR}/_sim_sensors)
  endfunction()
  _ocp_sr_esmf_add_sensors()
endif()
if(NOT TARGET ocp_sr_spf_aero)
  function(_ocp_sr_esmf_add_spf_aero)
    set(OCP_BUILD_TESTS OFF)
    include(${CMAKE_CURRENT_SOURCE_DIR}/../sr_spf/aero.cmake)
  endfunction()
  _ocp_sr_esmf_add_spf_aero()
endif()

# The core's sources: one per line, add more here.
set(OCP_SR_ESMF_CORE_SOURCES
  set_kernels.cpp
  sr_esmf.cpp
  aircraft_esmf_model.cpp
)
include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
add_library(ocp_sr_esmf_core STATIC ${OCP_SR_ESMF_CORE_SOURCES})
add_library(ocp::sr_esmf_core ALIAS ocp_sr_esmf_core)
# This folder (includes read "sr_esmf.hpp") and, through the sim and sr_spf targets, the
# repository root.
target_include_directories(ocp_sr_esmf_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ocp_sr_esmf_core PUBLIC ocp_sr_spf_aero ocp_sensors ocp_aircraft Eigen3::Eigen)
# C++20: the model interface is a concept (esmf_model.hpp).
target_compile_features(ocp_sr_esmf_core PUBLIC cxx_std_20)
set_target_properties(ocp_sr_esmf_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

ocp_standalone_warnings(ocp_sr_esmf_core)

ocp_standalone_tests_enabled(_ocp_sr_esmf_tests)

if(_ocp_sr_esmf_tests)
  add_executable(sr_esmf_test
    test/set_kernels_test.cpp
    test/sr_esmf_test.cpp
    test/remainder_test.cpp
    test/aircraft_esmf_test.cpp
  )
  target_link_libraries(sr_esmf_test PRIVATE ocp_sr_esmf_core GTest::gtest_main)
  ocp_standalone_warnings(sr_esmf_test)
  gtest_discover_tests(sr_esmf_test DISCOVERY_TIMEOUT 60)
endif()

# The benchmark: when the benchmark package is found, unless the top level switched benchmarks off.
ocp_standalone_bench_enabled(_ocp_sr_esmf_bench)
if(_ocp_sr_esmf_bench)
  add_executable(esmf_bench bench/esmf_bench.cpp)
  target_link_libraries(esmf_bench PRIVATE ocp_sr_esmf_core benchmark::benchmark)
  ocp_standalone_warnings(esmf_bench)
endif()

# The DDS adapter, in the top-level build.
if(COMMAND ocp_add_component)
  ocp_add_component(ocp_sr_esmf ADAPTER sr_esmf_component.cpp)
  target_link_libraries(ocp_sr_esmf PUBLIC ocp_sr_esmf_core)
endif()
