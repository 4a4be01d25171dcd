# components/aircraft_sim: the SeaScan simulator (README.md): core aircraft_sim.hpp, adapter
# ocp.aircraft_sim.Aircraft.
ocp_add_core(ocp_aircraft_sim_core
  SOURCES aircraft_sim.cpp
  LIBS ocp_aircraft ocp_wind ocp_actuators ocp_sensors
  TESTS test/aircraft_sim_test.cpp)

ocp_add_component(ocp_aircraft_sim
  ADAPTER aircraft_sim_component.cpp
  LIBS ocp_aircraft_sim_core ocp_aircraft_io
  TESTS test/aircraft_sim_component_test.cpp)
