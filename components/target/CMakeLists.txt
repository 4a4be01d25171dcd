# The adapter only: the core is sim/target (ocp_target).
ocp_add_component(ocp_target_component
  ADAPTER target_component.cpp)
target_link_libraries(ocp_target_component PUBLIC ocp_target)
