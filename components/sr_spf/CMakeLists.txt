# components/sr_spf: the square root sigma point filter (README.md).
#
# Targets:
#   ocp_sr_spf_core  static library, middleware-free (std, Eigen, and sim/target's header-only
#                    model functions through ocp_target): the generic SR-SPF, the target tracker
#                    and the actuator model of the filter's input (actuator_input.hpp)
#   sr_spf_test      GoogleTest executable (unless OCP_BUILD_TESTS or BUILD_TESTING is off)
#   spf_bench        Google Benchmark executable (only when the benchmark package is found and
#                    OCP_BUILD_BENCH is not off)
#
# Works from the top-level build (sim/ is added before components/, so ocp_target exists) and
# from a scratch top-level project, where this file adds sim/target (and through it sim/sensors)
# itself, without their tests.

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
if(NOT TARGET ocp_target)
  # A function scope, so the tests are switched off for that folder alone.
  function(_ocp_sr_spf_add_target)
    set(OCP_BUILD_TESTS OFF)
    add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../../sim/target
                     ${CMAKE_CURRENT_BINARY_DIR}/_sim_target)
  endfunction()
  _ocp_sr_spf_add_target()
endif()

# The core's sources: one per line, add more here.
set(OCP_SR_SPF_CORE_SOURCES
  sr_spf.cpp
  target_tracker.cpp
)
include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
add_library(ocp_sr_spf_core STATIC ${OCP_SR_SPF_CORE_SOURCES})
add_library(ocp::sr_spf_core ALIAS ocp_sr_spf_core)
# This folder (includes read "sr_spf.hpp") and, through ocp_target, the repository root.
target_include_directories(ocp_sr_spf_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ocp_sr_spf_core PUBLIC ocp_target Eigen3::Eigen)
target_compile_features(ocp_sr_spf_core PUBLIC cxx_std_17)
set_target_properties(ocp_sr_spf_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

ocp_standalone_warnings(ocp_sr_spf_core)

ocp_standalone_tests_enabled(_ocp_sr_spf_tests)

if(_ocp_sr_spf_tests)
  add_executable(sr_spf_test
    test/sr_spf_test.cpp
    test/target_tracker_test.cpp
    test/actuator_input_test.cpp
  )
  target_link_libraries(sr_spf_test PRIVATE ocp_sr_spf_core GTest::gtest_main)
  ocp_standalone_warnings(sr_spf_test)
  gtest_discover_tests(sr_spf_test DISCOVERY_TIMEOUT 60)
endif()

# The benchmark: when the benchmark package is found, unless the top level switched benchmarks off.
ocp_standalone_bench_enabled(_ocp_sr_spf_bench)
if(_ocp_sr_spf_bench)
  add_executable(spf_bench bench/spf_bench.cpp)
  target_link_libraries(spf_bench PRIVATE ocp_sr_spf_core benchmark::benchmark)
  ocp_standalone_warnings(spf_bench)
endif()

# The aircraft estimation models (aero.cmake) and the DDS adapter, in the top-level build.
if(COMMAND ocp_add_component)
  include(${CMAKE_CURRENT_SOURCE_DIR}/aero.cmake)
  ocp_add_component(ocp_sr_spf ADAPTER sr_spf_component.cpp)
  target_link_libraries(ocp_sr_spf PUBLIC ocp_sr_spf_core ocp_sr_spf_aero)
endif()
if(COMMAND ocp_add_component AND TARGET benchmark::benchmark)
  add_executable(aero_bench bench/aero_bench.cpp)
  target_link_libraries(aero_bench PRIVATE ocp_sr_spf_core ocp_sr_spf_aero benchmark::benchmark)
  ocp_standalone_warnings(aero_bench)
endif()
