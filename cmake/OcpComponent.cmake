# ocp_add_component(<target> CORE <files...> ADAPTER <files...> [LIBS <libs...>])
#
# One component folder = two libraries: <target>_core, the middleware-free algorithm
# (std, Eigen, NLopt, Boost only; never Fast DDS, yaml-cpp or ocp_core), and <target>, the
# thin adapter (*_component.cpp), an object library so that its OCP_REGISTER_COMPONENT
# registration is always linked in (ocp_link_components()).
set_property(GLOBAL PROPERTY OCP_COMPONENT_LIBS "")

function(ocp_add_component target)
  cmake_parse_arguments(ARG "" "" "CORE;ADAPTER;LIBS" ${ARGN})
  if(ARG_CORE)
    add_library(${target}_core STATIC ${ARG_CORE})
    target_include_directories(${target}_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${target}_core PUBLIC ${ARG_LIBS})
    ocp_set_warnings(${target}_core)
  endif()
  # An object library: its registration objects always end up in the executable.
  add_library(${target} OBJECT ${ARG_ADAPTER})
  target_link_libraries(${target} PUBLIC ocp_api ocp_msgs)
  if(ARG_CORE)
    target_link_libraries(${target} PUBLIC ${target}_core)
  endif()
  ocp_set_warnings(${target})
  set_property(GLOBAL APPEND PROPERTY OCP_COMPONENT_LIBS ${target})
endfunction()

# ocp_link_components(<exe>): links every component adapter defined so far.
function(ocp_link_components exe)
  get_property(libs GLOBAL PROPERTY OCP_COMPONENT_LIBS)
  target_link_libraries(${exe} PRIVATE ${libs})
endfunction()
