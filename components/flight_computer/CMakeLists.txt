# components/flight_computer: the SE555 autopilot analog (README.md): core flight_computer.hpp,
# adapter ocp.flight_computer.FlightComputer.
ocp_add_core(ocp_flight_computer_core
  SOURCES flight_computer.cpp
  LIBS ocp_aircraft
  TESTS test/flight_computer_test.cpp)

ocp_add_component(ocp_flight_computer
  ADAPTER flight_computer_component.cpp
  LIBS ocp_flight_computer_core ocp_aircraft_io
  TESTS test/flight_computer_component_test.cpp)
