# components/mavlink: the MAVLink v2 codec (mavlink.hpp), the payload side of the autopilot link
# (bridge.hpp) and a UDP endpoint (udp.hpp), middleware-free (std, POSIX sockets and libcrypto's
# SHA-256 for message signing); adapter ocp.io.MavlinkBridge.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
ocp_add_core(ocp_mavlink_core
  SOURCES mavlink.cpp bridge.cpp vehicle_link.cpp udp.cpp
  LIBS OpenSSL::Crypto
  TESTS test/mavlink_test.cpp test/bridge_test.cpp test/vehicle_link_test.cpp
  BENCH bench/mavlink_bench.cpp
  BENCH_NAME mavlink_bench)
if(TARGET mavlink_test)
  target_compile_definitions(mavlink_test PRIVATE OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

ocp_add_component(ocp_mavlink
  ADAPTER mavlink_bridge_component.cpp mavlink_endpoint_component.cpp
  LIBS ocp_mavlink_core
  TESTS test/mavlink_bridge_component_test.cpp test/mavlink_endpoint_component_test.cpp)
if(TARGET mavlink_component_test)
  target_compile_definitions(mavlink_component_test PRIVATE OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
