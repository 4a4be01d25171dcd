# ocp_types: the run-time type registry the generated IDL code registers into.
add_library(ocp_types STATIC src/type_registry.cpp)
target_include_directories(ocp_types PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ocp_types PUBLIC fastrtps fastcdr)
ocp_set_warnings(ocp_types)

# ocp_api: what a component author compiles against (no DDS entity is created here).
add_library(ocp_api STATIC
  src/error.cpp
  src/config_node.cpp
  src/params.cpp
  src/component.cpp
  src/serialized_port.cpp
  src/descriptor_tree.cpp
  src/deployment_parse.cpp
  src/assembly.cpp)
target_include_directories(ocp_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ocp_api PUBLIC spdlog::spdlog ocp_types ocp_msgs PRIVATE yaml-cpp)
target_compile_definitions(ocp_api PRIVATE OCP_VERSION="${PROJECT_VERSION}")
ocp_set_warnings(ocp_api)

# ocp_mcap: the MCAP writer and reader (std + libzstd only, no DDS): what the recorder, the
# replayer and the comparison tools build on. libzstd-dev ships no CMake package; find it by hand.
find_path(ZSTD_INCLUDE_DIR zstd.h REQUIRED)
find_library(ZSTD_LIBRARY zstd REQUIRED)
add_library(ocp_mcap STATIC
  src/mcap_records.cpp
  src/mcap_writer.cpp
  src/mcap_reader.cpp
  src/mcap_verify.cpp)
target_include_directories(ocp_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${ZSTD_INCLUDE_DIR})
target_link_libraries(ocp_mcap PRIVATE ${ZSTD_LIBRARY})
ocp_set_warnings(ocp_mcap)

# ocp_core: the container (DDS binding, executor) on top of the API.
# The container's parts: src/container_impl.hpp says which file holds what.
add_library(ocp_core STATIC
  src/dds.cpp
  src/container.cpp
  src/dds_binding.cpp
  src/lockstep_executor.cpp
  src/lockstep_tick.cpp
  src/realtime_executor.cpp
  src/health.cpp
  src/launcher.cpp
  src/idl_cdr.cpp
  src/introspect.cpp
  src/mcap_compare.cpp
  src/security.cpp)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(ocp_core PUBLIC ocp_api ocp_msgs ocp_mcap fastrtps fastcdr Threads::Threads
                      PRIVATE OpenSSL::Crypto)
ocp_set_warnings(ocp_core)
# ocp_core/test is added by the top level after components/, so its tests can link them.

# ocp_testing: the component test harness (ocp/testing/harness.hpp), for the components' tests.
add_library(ocp_testing STATIC src/testing/harness.cpp)
target_link_libraries(ocp_testing PUBLIC ocp_core)
ocp_set_warnings(ocp_testing)
