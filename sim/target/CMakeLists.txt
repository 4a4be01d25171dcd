# sim/target: the pursuit target (piecewise-constant velocity) and its range-bearing sensor.
ocp_add_core(ocp_target
  SOURCES target.cpp
  LIBS ocp_sensors
  TESTS test/target_test.cpp)
