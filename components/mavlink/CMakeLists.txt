# components/mavlink: the MAVLink v2 codec (mavlink.hpp), middleware-free (std and libcrypto's
# SHA-256 for message signing).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
ocp_add_core(ocp_mavlink_core
  SOURCES mavlink.cpp bridge.cpp
  LIBS OpenSSL::Crypto
  TESTS test/mavlink_test.cpp test/bridge_test.cpp
  BENCH bench/mavlink_bench.cpp
  BENCH_NAME mavlink_bench)
if(TARGET mavlink_test)
  target_compile_definitions(mavlink_test PRIVATE OCP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
