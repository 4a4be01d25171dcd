# Shared by the folders that build both inside the project and from a scratch top-level project
# (sim/*, components/flight_computer, components/sr_spf): include it by path, e.g.
#   include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
#
# ocp_standalone_warnings(target): the project's warnings (ocp_set_warnings) when the top level
#   defined them, the same flags otherwise.
# ocp_standalone_tests_enabled(var): var = ON unless the top level switched tests off
#   (OCP_BUILD_TESTS) or CTest's BUILD_TESTING is off; finds GoogleTest when ON.
# ocp_standalone_bench_enabled(var): var = ON when Google Benchmark is found, unless the top
#   level switched benchmarks off (OCP_BUILD_BENCH).
include_guard(GLOBAL)

function(ocp_standalone_warnings target)
  if(COMMAND ocp_set_warnings)
    ocp_set_warnings(${target})
  elseif(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
  endif()
endfunction()

macro(ocp_standalone_tests_enabled var)
  set(${var} ON)
  if(DEFINED OCP_BUILD_TESTS AND NOT OCP_BUILD_TESTS)
    set(${var} OFF)
  endif()
  if(DEFINED BUILD_TESTING AND NOT BUILD_TESTING)
    set(${var} OFF)
  endif()
  if(${var})
    if(NOT TARGET GTest::gtest_main)
      find_package(GTest REQUIRED)
    endif()
    include(GoogleTest)
  endif()
endmacro()

macro(ocp_standalone_bench_enabled var)
  set(${var} ON)
  if(DEFINED OCP_BUILD_BENCH AND NOT OCP_BUILD_BENCH)
    set(${var} OFF)
  endif()
  if(${var} AND NOT TARGET benchmark::benchmark)
    find_package(benchmark QUIET)
  endif()
  if(NOT TARGET benchmark::benchmark)
    set(${var} OFF)
  endif()
endmacro()
