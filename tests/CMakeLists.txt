# Integration tests: the `ocp` executable run as a user runs it, in real processes.
# Further arguments: libraries the test links besides GoogleTest.
function(ocp_add_exe_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    OCP_EXE="$<TARGET_FILE:ocp>"
    OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} ocp)
  ocp_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT ${OCP_TIMEOUT_120})
endfunction()

ocp_add_exe_test(cli_test)
ocp_add_exe_test(distributed_test)
ocp_add_exe_test(campaign_test)
ocp_add_exe_test(foxglove_test)

# Recording and replay through the executable; links the MCAP reader and the comparison.
ocp_add_exe_test(recording_test ocp_core)

# DDS Security: `ocp security init`, secured runs, intruders written with Fast DDS directly.
ocp_add_exe_test(security_test ocp_core)

# Missions through the real components, in this process (lockstep, real Fast DDS).
add_executable(mission_test mission_test.cpp)
target_link_libraries(mission_test PRIVATE ocp_core ocp_flight_computer_core ocp_sr_spf_core GTest::gtest_main)
ocp_link_components(mission_test)
target_compile_definitions(mission_test PRIVATE OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ocp_set_warnings(mission_test)
gtest_discover_tests(mission_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT ${OCP_TIMEOUT_300})

# The SR-ESMF component's guarantee on the way-point flight, in this process.
add_executable(esmf_mission_test esmf_mission_test.cpp)
target_link_libraries(esmf_mission_test PRIVATE ocp_core ocp_sr_esmf_core GTest::gtest_main)
ocp_link_components(esmf_mission_test)
target_compile_definitions(esmf_mission_test PRIVATE OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ocp_set_warnings(esmf_mission_test)
gtest_discover_tests(esmf_mission_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT ${OCP_TIMEOUT_300})

# The configure-time layering check fails on a core that links the middleware and on a hidden
# cross-folder include (and passes otherwise).
add_test(NAME Layering.CheckFailsOnMiddlewareInACoreAndOnAHiddenInclude
         COMMAND ${CMAKE_COMMAND} -DFIXTURE=${CMAKE_CURRENT_SOURCE_DIR}/layering/fixture
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/layering_work -DOCP_CMAKE_DIR=${PROJECT_SOURCE_DIR}/cmake
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check.cmake)

# The pop-up obstacle missions (NMPC + SR-ESMF + SPP) in this process.
add_executable(popup_mission_test popup_mission_test.cpp)
target_link_libraries(popup_mission_test PRIVATE ocp_core GTest::gtest_main)
ocp_link_components(popup_mission_test)
target_compile_definitions(popup_mission_test PRIVATE OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ocp_set_warnings(popup_mission_test)
gtest_discover_tests(popup_mission_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT ${OCP_TIMEOUT_600})

# HIL over MAVLink UDP loopback: the `ocp` executable runs the split missions in real time.
add_executable(hil_test hil_test.cpp)
target_link_libraries(hil_test PRIVATE ocp_core GTest::gtest_main)
ocp_link_components(hil_test)
target_compile_definitions(hil_test PRIVATE
  OCP_EXE="$<TARGET_FILE:ocp>"
  OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(hil_test ocp)
ocp_set_warnings(hil_test)
gtest_discover_tests(hil_test DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT ${OCP_TIMEOUT_120})
