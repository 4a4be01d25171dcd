# Google Benchmark programs. Results and the machine description: docs/performance.md.
ocp_add_idl(ocp_bench_msgs
  DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  FILES bench.idl
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/idl
  DEPENDS ocp_msgs)

add_executable(port_latency_bench port_latency_bench.cpp)
target_link_libraries(port_latency_bench PRIVATE ocp_core ocp_bench_msgs benchmark::benchmark)
ocp_set_warnings(port_latency_bench)

add_executable(lockstep_bench lockstep_bench.cpp)
target_link_libraries(lockstep_bench PRIVATE ocp_core benchmark::benchmark)
ocp_link_components(lockstep_bench)
target_compile_definitions(lockstep_bench PRIVATE OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ocp_set_warnings(lockstep_bench)

add_executable(distributed_bench distributed_bench.cpp)
target_link_libraries(distributed_bench PRIVATE ocp_core ocp_bench_msgs benchmark::benchmark)
ocp_link_components(distributed_bench)
target_compile_definitions(distributed_bench PRIVATE OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" OCP_EXE="$<TARGET_FILE:ocp>")
add_dependencies(distributed_bench ocp)
ocp_set_warnings(distributed_bench)

# MCAP writer throughput (1 KB samples, with and without zstd): docs/performance.md.
add_executable(mcap_bench mcap_bench.cpp)
target_link_libraries(mcap_bench PRIVATE ocp_mcap ocp_bench_msgs benchmark::benchmark)
ocp_set_warnings(mcap_bench)

if(TARGET ocp_aircraft_sim_core)
  add_executable(sim_bench sim_bench.cpp)
  target_link_libraries(sim_bench PRIVATE ocp_aircraft_sim_core benchmark::benchmark)
  ocp_set_warnings(sim_bench)
endif()

# Soak: 50 components, topics at 1 kHz, real time, ten minutes (not CI): docs/performance.md.
add_executable(soak soak.cpp)
target_link_libraries(soak PRIVATE ocp_core)
ocp_set_warnings(soak)
