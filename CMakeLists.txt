cmake_minimum_required(VERSION 3.25)
project(ocp VERSION 0.1.0 LANGUAGES CXX)

# One build for the framework, the components, the simulator, tests and benchmarks.
# Every dependency is a Debian 12 package found with find_package (scripts/install_deps.sh).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Release by default, at -O2 like RelWithDebInfo (the same floating-point results, so the
# recordings in tests/data compare bit for bit in either), without the debug information: it was
# 0.9 GB of objects and most of the build's time. RelWithDebInfo for debugging
# (OCP_BUILD_TYPE=RelWithDebInfo scripts/build.sh, or -DCMAKE_BUILD_TYPE).
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

option(OCP_BUILD_TESTS "Build the tests" ON)
option(OCP_BUILD_BENCH "Build the benchmarks" ON)
# AddressSanitizer (leaks included) and UndefinedBehaviorSanitizer, halting at the first report:
# scripts/sanitize.sh builds the suite so and runs it (docs/sanitizers.md).
option(OCP_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(OCP_SANITIZE)
  # -g1: line tables for the reports' stack traces, at a fraction of -g's compile time.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined)
endif()
option(OCP_TSAN "Build with -fsanitize=thread (not with OCP_SANITIZE)" OFF)
if(OCP_TSAN)
  if(OCP_SANITIZE)
    message(FATAL_ERROR "OCP_TSAN and OCP_SANITIZE exclude each other")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=thread)
endif()
# Test time limits (seconds, scaled: a sanitized build runs the missions several times slower).
if(OCP_SANITIZE OR OCP_TSAN)
  set(OCP_TEST_TIMEOUT_SCALE 6)
else()
  set(OCP_TEST_TIMEOUT_SCALE 1)
endif()
foreach(t 120 300 600)
  math(EXPR OCP_TIMEOUT_${t} "${t} * ${OCP_TEST_TIMEOUT_SCALE}")
endforeach()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(OcpWarnings)
include(OcpIdl)
include(OcpComponent)

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost REQUIRED)
find_package(NLopt REQUIRED CONFIG)
find_package(Threads REQUIRED)

if(OCP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(OCP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# The shared contract: every idl/*.idl becomes the library ocp_msgs.
ocp_add_idl(ocp_msgs
  DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/idl
  FILES header.idl signal.idl vehicle.idl estimation.idl planning.idl ground.idl health.idl clock.idl target.idl control.idl link.idl
        evaluation.idl)

add_subdirectory(ocp_core)
# The middleware-free simulator libraries first: component adapters link them.
add_subdirectory(sim)
add_subdirectory(components)
add_subdirectory(ocp_core/cli)

if(OCP_BUILD_TESTS)
  add_subdirectory(ocp_core/test)
  add_subdirectory(tests)
endif()
if(OCP_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# No core links the middleware; no folder includes another's headers without linking it.
ocp_check_layering()
