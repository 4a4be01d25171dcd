# components/demo: the framework's demo blocks (README.md): set point, PI controller, plant.
ocp_add_core(ocp_demo_core
  SOURCES demo_blocks.cpp
  TESTS test/demo_blocks_test.cpp)

ocp_add_component(ocp_demo
  ADAPTER demo_component.cpp
  LIBS ocp_demo_core
  TESTS test/demo_component_test.cpp)
