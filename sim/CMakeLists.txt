add_subdirectory(aircraft)
