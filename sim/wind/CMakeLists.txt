# sim/wind: steady wind, 1-cosine gusts and MIL-F-8785C Dryden turbulence (README.md).
ocp_add_core(ocp_wind
  SOURCES wind_model.cpp
  LIBS Eigen3::Eigen
  TESTS test/wind_test.cpp
  TEST_LIBS ocp_aircraft)
