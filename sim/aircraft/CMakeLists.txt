# sim/aircraft: the SeaScan aircraft model library (middleware-free: Eigen, Boost headers, std).
#
# Targets:
#   ocp_aircraft         static library (parameters, trim, linearisation) + the header-only model;
#                        include as "sim/aircraft/aircraft_model.hpp"
#   aircraft_model_test  GoogleTest executable (when tests are enabled)
#
# Works both from the top-level build (add_subdirectory(sim/aircraft)) and from a scratch
# top-level project; dependencies are only looked up when the parent has not found them already.

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
if(NOT TARGET Boost::headers AND NOT TARGET Boost::boost)
  find_package(Boost REQUIRED)
endif()
if(TARGET Boost::headers)
  set(OCP_AIRCRAFT_BOOST_TARGET Boost::headers)
else()
  set(OCP_AIRCRAFT_BOOST_TARGET Boost::boost)
endif()

include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/OcpStandalone.cmake)
add_library(ocp_aircraft STATIC
  aircraft_params.cpp
  trim.cpp
)
add_library(ocp::aircraft ALIAS ocp_aircraft)
# The repository root, so that includes read "sim/aircraft/...".
target_include_directories(ocp_aircraft PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(ocp_aircraft PUBLIC Eigen3::Eigen ${OCP_AIRCRAFT_BOOST_TARGET})
target_compile_features(ocp_aircraft PUBLIC cxx_std_17)
set_target_properties(ocp_aircraft PROPERTIES POSITION_INDEPENDENT_CODE ON)

ocp_standalone_warnings(ocp_aircraft)

# Tests: built unless the top-level project switched them off (OCP_BUILD_TESTS) or CTest's
# BUILD_TESTING is off.
ocp_standalone_tests_enabled(_ocp_aircraft_tests)

if(_ocp_aircraft_tests)
  add_executable(aircraft_model_test
    test/aircraft_model_test.cpp
    test/hyper_dual_test.cpp
  )
  target_link_libraries(aircraft_model_test PRIVATE ocp_aircraft GTest::gtest_main)
  ocp_standalone_warnings(aircraft_model_test)
  gtest_discover_tests(aircraft_model_test DISCOVERY_TIMEOUT 60)
endif()
