add_subdirectory(aircraft)
add_subdirectory(wind)
add_subdirectory(actuators)
