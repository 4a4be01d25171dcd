# components/sr_spf: the square-root sigma point filter (README.md, AERO.md): the generic SR-SPF,
# its aircraft estimation models (the 34-state aero model, the two-step method), the actuator
# model of the filter's input and the target tracker; adapters ocp.sr_spf.AircraftAero,
# ocp.sr_spf.TwoStep, ocp.sr_spf.TargetTracker.
ocp_add_core(ocp_sr_spf_core
  SOURCES sr_spf.cpp target_tracker.cpp target_track.cpp aero_model.cpp two_step.cpp plant_input.cpp smoother.cpp
          aircraft_estimator.cpp
  LIBS ocp_target ocp_sensors ocp_aircraft
  TESTS test/sr_spf_test.cpp test/target_tracker_test.cpp test/actuator_input_test.cpp
        test/aero_model_test.cpp test/two_step_test.cpp test/plant_input_test.cpp
        test/target_track_test.cpp test/smoother_test.cpp
  TEST_LIBS ocp_actuators
  BENCH bench/spf_bench.cpp
  BENCH_NAME spf_bench)
if(OCP_BUILD_BENCH)
  add_executable(aero_bench bench/aero_bench.cpp)
  target_include_directories(aero_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(aero_bench PRIVATE ocp_sr_spf_core benchmark::benchmark)
  ocp_set_warnings(aero_bench)
endif()

ocp_add_component(ocp_sr_spf
  ADAPTER sr_spf_component.cpp
  LIBS ocp_sr_spf_core ocp_aircraft_io
  TESTS test/sr_spf_component_test.cpp)
