# The two kinds of libraries a folder under sim/ or components/ defines, and the checks that
# keep the layering visible in the build (docs/architecture.md, "Layering").
#
# ocp_add_core(<target> [SOURCES <files...>] [LIBS <libs...>]
#              [TESTS <files...>] [TEST_LIBS <libs...>] [TEST_NAME <exe>]
#              [BENCH <files...>] [BENCH_LIBS <libs...>] [BENCH_NAME <exe>])
#   A middleware-free library: std, Eigen, Boost, NLopt and other cores only (checked at
#   configure time: no core reaches Fast DDS, yaml-cpp, spdlog or the framework). Without
#   SOURCES it is header-only. Its headers are included by their path from the repository root
#   ("sim/aircraft/aircraft_model.hpp", "components/spp/planner.hpp"); inside the folder by
#   name. TESTS: a GoogleTest executable (default name <folder>_test) that sees the folder's
#   headers by name; BENCH: a Google Benchmark executable (default <folder>_bench), built when
#   benchmarks are on.
#
# ocp_add_component(<target> [ADAPTER <files...>] [LIBRARY <files...>] [LIBS <libs...>]
#                   [TESTS <files...>] [TEST_LIBS <libs...>] [TEST_NAME <exe>])
#   ADAPTER: the component adapters (*_component.cpp), an object library linking the framework
#   API (ocp_api, ocp_msgs) and LIBS, so that its OCP_REGISTER_COMPONENT registrations always
#   end up in an executable (ocp_link_components()). LIBRARY instead: adapter-side code shared
#   by several adapters (message conversions), a static library on the same API. TESTS: the
#   adapter's tests with the component harness (ocp_testing), default name
#   <folder>_component_test.
#
# ocp_link_components(<exe>): links every component adapter defined so far.
#
# ocp_check_layering(): run once at the end of the top-level CMakeLists.txt. Fails the
#   configuration when a core's link closure holds the middleware, or when a source file of any
#   target includes a header of another folder under sim/ or components/
#   (#include "components/<folder>/..." or "sim/<folder>/...") without linking a library of
#   that folder.
include_guard(GLOBAL)

set_property(GLOBAL PROPERTY OCP_COMPONENT_LIBS "")
set_property(GLOBAL PROPERTY OCP_CORE_TARGETS "")

# What no core may reach.
set(OCP_MIDDLEWARE_TARGETS fastrtps fastcdr yaml-cpp spdlog::spdlog spdlog ocp_types ocp_msgs
    ocp_api ocp_core ocp_mcap ocp_testing)

# "components/spp" for a target defined in components/spp (or its subfolders), "" elsewhere.
function(_ocp_folder_of dir out)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${dir})
  if(rel MATCHES "^((components|sim)/[A-Za-z0-9_]+)")
    set(${out} ${CMAKE_MATCH_1} PARENT_SCOPE)
  else()
    set(${out} "" PARENT_SCOPE)
  endif()
endfunction()

function(_ocp_register_folder_target target)
  _ocp_folder_of(${CMAKE_CURRENT_SOURCE_DIR} folder)
  if(folder)
    string(REPLACE "/" "__" key ${folder})
    set_property(GLOBAL APPEND PROPERTY OCP_FOLDER_TARGETS_${key} ${target})
  endif()
endfunction()

function(_ocp_add_test_exe name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  ocp_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

function(ocp_add_core target)
  cmake_parse_arguments(ARG "" "TEST_NAME;BENCH_NAME"
                        "SOURCES;LIBS;TESTS;TEST_LIBS;BENCH;BENCH_LIBS" ${ARGN})
  get_filename_component(folder_name ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  if(ARG_SOURCES)
    add_library(${target} STATIC ${ARG_SOURCES})
    target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(${target} PUBLIC ${ARG_LIBS})
    ocp_set_warnings(${target})
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${target} INTERFACE ${ARG_LIBS})
  endif()
  set_property(GLOBAL APPEND PROPERTY OCP_CORE_TARGETS ${target})
  _ocp_register_folder_target(${target})
  if(ARG_TESTS AND OCP_BUILD_TESTS)
    if(NOT ARG_TEST_NAME)
      set(ARG_TEST_NAME ${folder_name}_test)
    endif()
    _ocp_add_test_exe(${ARG_TEST_NAME} SOURCES ${ARG_TESTS} LIBS ${target} ${ARG_TEST_LIBS})
  endif()
  if(ARG_BENCH AND OCP_BUILD_BENCH)
    if(NOT ARG_BENCH_NAME)
      set(ARG_BENCH_NAME ${folder_name}_bench)
    endif()
    add_executable(${ARG_BENCH_NAME} ${ARG_BENCH})
    target_include_directories(${ARG_BENCH_NAME} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${ARG_BENCH_NAME} PRIVATE ${target} ${ARG_BENCH_LIBS} benchmark::benchmark)
    ocp_set_warnings(${ARG_BENCH_NAME})
  endif()
endfunction()

function(ocp_add_component target)
  cmake_parse_arguments(ARG "" "TEST_NAME" "ADAPTER;LIBRARY;LIBS;TESTS;TEST_LIBS" ${ARGN})
  get_filename_component(folder_name ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  if(ARG_ADAPTER)
    # An object library: its registration objects always end up in the executable.
    add_library(${target} OBJECT ${ARG_ADAPTER})
    set_property(GLOBAL APPEND PROPERTY OCP_COMPONENT_LIBS ${target})
  elseif(ARG_LIBRARY)
    add_library(${target} STATIC ${ARG_LIBRARY})
  else()
    message(FATAL_ERROR "ocp_add_component(${target}): ADAPTER or LIBRARY sources needed")
  endif()
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PUBLIC ocp_api ocp_msgs ${ARG_LIBS})
  ocp_set_warnings(${target})
  _ocp_register_folder_target(${target})
  if(ARG_TESTS AND OCP_BUILD_TESTS)
    if(NOT ARG_TEST_NAME)
      set(ARG_TEST_NAME ${folder_name}_component_test)
    endif()
    _ocp_add_test_exe(${ARG_TEST_NAME} SOURCES ${ARG_TESTS} LIBS ${target} ocp_testing ${ARG_TEST_LIBS})
  endif()
endfunction()

function(ocp_link_components exe)
  get_property(libs GLOBAL PROPERTY OCP_COMPONENT_LIBS)
  target_link_libraries(${exe} PRIVATE ${libs})
endfunction()

# The targets `target` links, directly or through others (names only; generator expressions
# and plain library files are skipped).
function(_ocp_link_closure target out)
  set(seen "")
  set(todo ${target})
  while(todo)
    list(POP_FRONT todo t)
    if(NOT TARGET ${t} OR t IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${t})
    get_target_property(aliased ${t} ALIASED_TARGET)
    if(aliased)
      list(APPEND todo ${aliased})
    endif()
    get_target_property(type ${t} TYPE)
    set(props INTERFACE_LINK_LIBRARIES)
    if(NOT type STREQUAL "INTERFACE_LIBRARY")
      list(APPEND props LINK_LIBRARIES)
    endif()
    foreach(p ${props})
      get_target_property(libs ${t} ${p})
      if(libs)
        foreach(l ${libs})
          if(NOT l MATCHES "^\\$<" AND NOT l MATCHES "^::@")
            list(APPEND todo ${l})
          endif()
        endforeach()
      endif()
    endforeach()
  endwhile()
  set(${out} ${seen} PARENT_SCOPE)
endfunction()

function(_ocp_all_targets dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(s ${subdirs})
    _ocp_all_targets(${s} more)
    list(APPEND targets ${more})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

function(ocp_check_layering)
  set(problems "")
  get_property(cores GLOBAL PROPERTY OCP_CORE_TARGETS)
  foreach(core ${cores})
    _ocp_link_closure(${core} closure)
    foreach(m ${OCP_MIDDLEWARE_TARGETS})
      if(m IN_LIST closure)
        string(APPEND problems "\n  core ${core} links ${m} (cores are middleware-free)")
      endif()
    endforeach()
  endforeach()
  _ocp_all_targets(${PROJECT_SOURCE_DIR} targets)
  foreach(t ${targets})
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "INTERFACE_LIBRARY" OR type STREQUAL "UTILITY")
      continue()
    endif()
    get_target_property(src_dir ${t} SOURCE_DIR)
    _ocp_folder_of(${src_dir} own)
    get_target_property(sources ${t} SOURCES)
    _ocp_link_closure(${t} closure)
    # The target's sources and the headers beside them.
    set(files "")
    foreach(s ${sources})
      if(s MATCHES "^\\$<" OR NOT s MATCHES "\\.(cpp|hpp)$")
        continue()
      endif()
      if(NOT IS_ABSOLUTE ${s})
        set(s ${src_dir}/${s})
      endif()
      if(NOT EXISTS ${s} OR s MATCHES "^${PROJECT_BINARY_DIR}")
        continue()
      endif()
      get_filename_component(d ${s} DIRECTORY)
      file(GLOB headers ${d}/*.hpp)
      list(APPEND files ${s} ${headers})
    endforeach()
    list(REMOVE_DUPLICATES files)
    foreach(s ${files})
      file(STRINGS ${s} includes REGEX "^#include \"(components|sim)/")
      foreach(line ${includes})
        string(REGEX MATCH "\"((components|sim)/[A-Za-z0-9_]+)/" _ ${line})
        set(folder ${CMAKE_MATCH_1})
        if(folder STREQUAL own)
          continue()
        endif()
        string(REPLACE "/" "__" key ${folder})
        get_property(owners GLOBAL PROPERTY OCP_FOLDER_TARGETS_${key})
        set(linked OFF)
        foreach(o ${owners})
          if(o IN_LIST closure)
            set(linked ON)
          endif()
        endforeach()
        if(NOT linked)
          file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${s})
          string(APPEND problems "\n  ${rel} (target ${t}) includes ${folder}/ but links none of its libraries (${owners})")
        endif()
      endforeach()
    endforeach()
  endforeach()
  if(problems)
    message(FATAL_ERROR "layering check failed:${problems}")
  endif()
endfunction()
