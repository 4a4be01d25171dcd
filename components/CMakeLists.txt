add_subdirectory(demo)
add_subdirectory(ground_station)
