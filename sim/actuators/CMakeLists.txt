# sim/actuators: the five actuator channels of the paper's eq. (33) input (limits, rate limit,
# lag, injectable failures); middleware-free: Eigen, std and the aircraft model's input indices.
#
# Targets:
#   ocp_actuators   static library; include as "sim/actuators/actuator_bank.hpp"
#   actuators_test  GoogleTest executable (when tests are enabled)
#
# Works both from the top-level build (sim/CMakeLists.txt, after sim/aircraft) and from a
# scratch top-level project; pulls in sim/aircraft itself when nobody has added it yet.

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
if(NOT TARGET ocp_aircraft)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../aircraft ${CMAKE_CURRENT_BINARY_DIR}/aircraft)
endif()

include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
add_library(ocp_actuators STATIC actuator_bank.cpp)
add_library(ocp::actuators ALIAS ocp_actuators)
# The repository root, so that includes read "sim/actuators/...".
target_include_directories(ocp_actuators PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(ocp_actuators PUBLIC Eigen3::Eigen ocp_aircraft)
target_compile_features(ocp_actuators PUBLIC cxx_std_17)
set_target_properties(ocp_actuators PROPERTIES POSITION_INDEPENDENT_CODE ON)

ocp_standalone_warnings(ocp_actuators)

# Tests: built unless the top-level project switched them off (OCP_BUILD_TESTS) or CTest's
# BUILD_TESTING is off.
ocp_standalone_tests_enabled(_ocp_actuators_tests)

if(_ocp_actuators_tests)
  add_executable(actuators_test test/actuators_test.cpp)
  target_link_libraries(actuators_test PRIVATE ocp_actuators GTest::gtest_main)
  ocp_standalone_warnings(actuators_test)
  gtest_discover_tests(actuators_test DISCOVERY_TIMEOUT 60)
endif()
