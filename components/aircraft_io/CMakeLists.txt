# components/aircraft_io: what several adapters share about the aircraft (README.md): the
# conversions between the vehicle messages (idl/vehicle.idl) and the simulator libraries' types.
# Adapter-side (it links the messages); the cores never see it.
ocp_add_component(ocp_aircraft_io
  LIBRARY aircraft_io.cpp
  LIBS ocp_sensors ocp_aircraft
  TESTS test/aircraft_io_test.cpp)
