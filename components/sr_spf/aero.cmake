# components/sr_spf/aero.cmake: the SR-SPF's aircraft estimation models (AERO.md), middleware-free
# (Eigen, std, sim/aircraft, sim/sensors). Included by components/sr_spf/CMakeLists.txt, or by a
# scratch top-level project that has added sim/aircraft and sim/sensors first.
#
# Targets:
#   ocp_sr_spf_aero    static library: aero_model (34 states, the primary approach) and two_step
#                      (18 states + the least-squares fit); include as
#                      "components/sr_spf/aero_model.hpp", "components/sr_spf/two_step.hpp"
#   sr_spf_aero_test   GoogleTest executable (when tests are enabled)

if(NOT TARGET ocp_aircraft OR NOT TARGET ocp_sensors)
  message(FATAL_ERROR "components/sr_spf/aero.cmake needs the targets ocp_aircraft and ocp_sensors "
                      "(add sim/aircraft and sim/sensors first)")
endif()

set(_ocp_aero_dir ${CMAKE_CURRENT_LIST_DIR})

include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
add_library(ocp_sr_spf_aero STATIC
  ${_ocp_aero_dir}/aero_model.cpp
  ${_ocp_aero_dir}/two_step.cpp
)
add_library(ocp::sr_spf_aero ALIAS ocp_sr_spf_aero)
# The repository root, so that includes read "components/sr_spf/...".
target_include_directories(ocp_sr_spf_aero PUBLIC ${_ocp_aero_dir}/../..)
target_link_libraries(ocp_sr_spf_aero PUBLIC ocp_aircraft ocp_sensors)
target_compile_features(ocp_sr_spf_aero PUBLIC cxx_std_17)
set_target_properties(ocp_sr_spf_aero PROPERTIES POSITION_INDEPENDENT_CODE ON)

ocp_standalone_warnings(ocp_sr_spf_aero)

# Tests: built unless the top-level project switched them off (OCP_BUILD_TESTS) or CTest's
# BUILD_TESTING is off.
ocp_standalone_tests_enabled(_ocp_aero_tests)

if(_ocp_aero_tests)
  add_executable(sr_spf_aero_test
    ${_ocp_aero_dir}/test/aero_model_test.cpp
    ${_ocp_aero_dir}/test/two_step_test.cpp
  )
  target_link_libraries(sr_spf_aero_test PRIVATE ocp_sr_spf_aero GTest::gtest_main)
  ocp_standalone_warnings(sr_spf_aero_test)
  gtest_discover_tests(sr_spf_aero_test DISCOVERY_TIMEOUT 60)
endif()
