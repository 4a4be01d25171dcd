# components/target: ocp.target.Target, the adapter of the pursuit target (core: sim/target).
ocp_add_component(ocp_target_component
  ADAPTER target_component.cpp
  LIBS ocp_target
  TESTS test/target_component_test.cpp)
