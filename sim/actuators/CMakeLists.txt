# sim/actuators: the five actuator channels of eq. (33): limits, rate limit, lag, failures.
ocp_add_core(ocp_actuators
  SOURCES actuator_bank.cpp
  LIBS ocp_aircraft
  TESTS test/actuators_test.cpp)
