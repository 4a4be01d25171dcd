add_executable(ocp main.cpp campaign.cpp)
target_link_libraries(ocp PRIVATE ocp_core CLI11::CLI11)
ocp_link_components(ocp)
ocp_set_warnings(ocp)
