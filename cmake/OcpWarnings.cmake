# ocp_set_warnings(target): the project's warning set, applied to our own code only
# (never to fastddsgen's generated sources, which we do not own).
function(ocp_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter -Wno-missing-field-initializers)
endfunction()

option(OCP_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
if(OCP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
