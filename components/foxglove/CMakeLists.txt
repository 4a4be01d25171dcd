# components/foxglove: a live view of a running deployment in Foxglove (README.md): the
# WebSocket server core (Boost.Beast, nlohmann::json), adapter ocp.io.Foxglove.
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
ocp_add_core(ocp_foxglove_core
  SOURCES foxglove_server.cpp
  LIBS Threads::Threads nlohmann_json::nlohmann_json
  TESTS test/foxglove_server_test.cpp
  TEST_NAME foxglove_server_test
  BENCH bench/foxglove_bench.cpp
  BENCH_NAME foxglove_bench)

ocp_add_component(ocp_foxglove
  ADAPTER foxglove_component.cpp
  LIBS ocp_foxglove_core)
