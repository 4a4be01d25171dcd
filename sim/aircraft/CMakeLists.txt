# sim/aircraft: the SeaScan aircraft model library (README.md): parameters, the model templated
# on the scalar (double, AutoDiff, intervals, hyper-duals), trim, linearisation.
ocp_add_core(ocp_aircraft
  SOURCES aircraft_params.cpp trim.cpp
  LIBS Eigen3::Eigen Boost::headers
  TESTS test/aircraft_model_test.cpp test/hyper_dual_test.cpp
  TEST_NAME aircraft_model_test)
