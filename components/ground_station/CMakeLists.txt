# components/ground_station: the mission timeline (README.md): core timeline.hpp, adapter
# ocp.ground_station.GroundStation.
ocp_add_core(ocp_ground_station_core
  SOURCES timeline.cpp
  TESTS test/timeline_test.cpp)

ocp_add_component(ocp_ground_station
  ADAPTER ground_station_component.cpp
  LIBS ocp_ground_station_core
  TESTS test/ground_station_component_test.cpp)
