# The layering check (cmake/OcpComponent.cmake, ocp_check_layering) must fail the configuration
# of tests/layering/fixture when a core links the middleware or a folder includes another's
# header without linking it, and pass when neither happens.
#   cmake -DFIXTURE=<fixture> -DWORK=<scratch dir> -DOCP_CMAKE_DIR=<cmake/> -P check.cmake
function(configure name a_libs b_libs expect_ok expect_text)
  set(dir ${WORK}/${name})
  file(REMOVE_RECURSE ${dir})
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${FIXTURE} -B ${dir} -DOCP_CMAKE_DIR=${OCP_CMAKE_DIR}
                          "-DA_LIBS=${a_libs}" "-DB_LIBS=${b_libs}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(expect_ok AND NOT rc EQUAL 0)
    message(FATAL_ERROR "${name}: expected the configuration to pass:\n${out}${err}")
  endif()
  if(NOT expect_ok AND rc EQUAL 0)
    message(FATAL_ERROR "${name}: expected the layering check to fail the configuration")
  endif()
  if(expect_text)
    string(FIND "${err}" "${expect_text}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "${name}: expected '${expect_text}' in:\n${err}")
    endif()
  endif()
  message(STATUS "${name}: as expected")
endfunction()

configure(clean "" fixture_a_core ON "")
configure(core_links_middleware yaml-cpp fixture_a_core OFF "core fixture_a_core links yaml-cpp")
configure(core_reaches_middleware_through_another yaml-cpp fixture_a_core OFF "core fixture_b_core links yaml-cpp")
configure(hidden_include "" "" OFF "includes components/a/ but links none of its libraries")
file(REMOVE_RECURSE ${WORK})
