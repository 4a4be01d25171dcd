# components/spp: the streamline path planner (README.md).
#
# Targets:
#   ocp_spp_core  static library, middleware-free (std and Eigen): the flow field of eqs. 26-29,
#                 the path recursion of eq. 30 (RK4), the clearance guard, the planner (options,
#                 scores, trajectory for eq. 31, way points) and the pursuit helper of eq. 36
#   spp_test      GoogleTest executable (unless OCP_BUILD_TESTS or BUILD_TESTING is off)
#   spp_bench     Google Benchmark executable (only when the benchmark package is found and
#                 OCP_BUILD_BENCH is not off)
#
# Works from the top-level build and from a scratch top-level project (or cmake -S components/spp).

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()

# The core's sources: one per line, add more here.
set(OCP_SPP_CORE_SOURCES
  streamline.cpp
  guard.cpp
  pursuit.cpp
  planner.cpp
)
include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
add_library(ocp_spp_core STATIC ${OCP_SPP_CORE_SOURCES})
add_library(ocp::spp_core ALIAS ocp_spp_core)
# This folder (includes read "planner.hpp").
target_include_directories(ocp_spp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ocp_spp_core PUBLIC Eigen3::Eigen)
# std::span in the headers.
target_compile_features(ocp_spp_core PUBLIC cxx_std_20)
set_target_properties(ocp_spp_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Without any build type (a standalone configure without -DCMAKE_BUILD_TYPE; the top level
# defaults to RelWithDebInfo) the core is still optimized: unoptimized Eigen is ~50x slower, and
# the property tests run thousands of planning cycles. The tests' own code is not affected.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  target_compile_options(ocp_spp_core PRIVATE -O2)
endif()

ocp_standalone_warnings(ocp_spp_core)

ocp_standalone_tests_enabled(_ocp_spp_tests)

if(_ocp_spp_tests)
  add_executable(spp_test
    test/streamline_test.cpp
    test/guard_test.cpp
    test/planner_test.cpp
    test/pursuit_test.cpp
    test/leak_test.cpp
  )
  target_link_libraries(spp_test PRIVATE ocp_spp_core GTest::gtest_main)
  ocp_standalone_warnings(spp_test)
  gtest_discover_tests(spp_test DISCOVERY_TIMEOUT 60)
endif()

# The benchmark: when the benchmark package is found, unless the top level switched benchmarks off.
ocp_standalone_bench_enabled(_ocp_spp_bench)
if(_ocp_spp_bench)
  add_executable(spp_bench bench/spp_bench.cpp)
  target_link_libraries(spp_bench PRIVATE ocp_spp_core benchmark::benchmark)
  ocp_standalone_warnings(spp_bench)
endif()

# The DDS adapter, in the top-level build: the component ocp.plan.Spp.
if(COMMAND ocp_add_component)
  ocp_add_component(ocp_spp ADAPTER spp_component.cpp)
  target_link_libraries(ocp_spp PUBLIC ocp_spp_core)
endif()
