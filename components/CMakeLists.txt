add_subdirectory(demo)
add_subdirectory(ground_station)
add_subdirectory(aircraft_sim)
add_subdirectory(target)
