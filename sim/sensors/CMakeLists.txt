# sim/sensors: the SeaScan sensor suite simulated from the model's truth, and its measurement-row
# layout (measurement_rows.hpp) that the estimators' h functions share.
ocp_add_core(ocp_sensors
  SOURCES sensor_suite.cpp measurement_rows.cpp
  LIBS ocp_aircraft
  TESTS test/sensors_test.cpp)
