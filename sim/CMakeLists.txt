add_subdirectory(aircraft)
add_subdirectory(sensors)
add_subdirectory(target)
