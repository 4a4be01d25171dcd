cmake_minimum_required(VERSION 3.25)
# Script mode (cmake -P): writes <stem>_traits.hpp and <stem>_registry.cpp for one IDL file.
# Inputs: IDL, INCLUDE_DIRS, OUT_TRAITS, OUT_REGISTRY, STEM.
#
# Convention checked here: every IDL file declares its types in `module ocp { module msg {`.

set(seen "")
set(text "")
# Inline #include "x.idl" recursively, each file once, includes first: the result is one
# self-contained IDL document (what the MCAP omgidl schema encoding expects).
function(ocp_inline path)
  get_filename_component(abs "${path}" ABSOLUTE)
  if(abs IN_LIST seen)
    return()
  endif()
  list(APPEND seen "${abs}")
  set(seen "${seen}" PARENT_SCOPE)
  # Split into lines without CMake's list rules getting in the way: an unbalanced [ or ] (say in
  # a comment "in (-pi, pi]") would stop ';' from separating list items, so brackets and
  # semicolons are masked while the lines are walked and restored afterwards.
  file(READ "${abs}" raw)
  string(REPLACE "[" "@OCP_LB@" raw "${raw}")
  string(REPLACE "]" "@OCP_RB@" raw "${raw}")
  string(REPLACE ";" "@OCP_SC@" raw "${raw}")
  string(REPLACE "\n" ";" lines "${raw}")
  set(body "")
  foreach(line IN LISTS lines)
    if(line MATCHES "^[ \t]*#include[ \t]+\"([^\"]+)\"")
      set(inc "${CMAKE_MATCH_1}")
      set(found "")
      foreach(dir IN LISTS INCLUDE_DIRS)
        if(NOT found AND EXISTS "${dir}/${inc}")
          set(found "${dir}/${inc}")
        endif()
      endforeach()
      if(NOT found)
        message(FATAL_ERROR "${abs}: cannot find included IDL file ${inc}")
      endif()
      ocp_inline("${found}")
      set(seen "${seen}" PARENT_SCOPE)
    elseif(line MATCHES "^[ \t]*//")
      # comments are documentation for humans; the schema keeps only declarations
    else()
      string(APPEND body "${line}\n")
    endif()
  endforeach()
  string(REPLACE "@OCP_LB@" "[" body "${body}")
  string(REPLACE "@OCP_RB@" "]" body "${body}")
  string(REPLACE "@OCP_SC@" ";" body "${body}")
  string(APPEND text "${body}")
  set(text "${text}" PARENT_SCOPE)
endfunction()

file(READ "${IDL}" own)
if(NOT own MATCHES "module[ \t\r\n]+ocp[ \t\r\n]*{[ \t\r\n]*module[ \t\r\n]+msg")
  message(FATAL_ERROR "${IDL}: types must be declared in `module ocp { module msg {`")
endif()
ocp_inline("${IDL}")
string(REGEX REPLACE "\n\n+" "\n" text "${text}")
# The text is the MCAP schema (encoding omgidl): standard readers must parse it. Foxglove's
# omgidl parser reads decimal integer literals only.
string(REGEX MATCH "[^A-Za-z0-9_]0[xX][0-9A-Fa-f]+" hex "${text}")
if(hex)
  message(FATAL_ERROR "${IDL}: hexadecimal literal '${hex}': write it in decimal (the IDL text is the MCAP schema, and @foxglove/omgidl-parser reads decimal only)")
endif()

# The structs this file declares (not those it includes).
string(REGEX REPLACE "//[^\n]*" "" own_nocomments "${own}")
string(REGEX MATCHALL "struct[ \t\r\n]+[A-Za-z_][A-Za-z0-9_]*[ \t\r\n]*{" decls "${own_nocomments}")
set(structs "")
foreach(d IN LISTS decls)
  string(REGEX REPLACE "struct[ \t\r\n]+([A-Za-z_][A-Za-z0-9_]*).*" "\\1" name "${d}")
  list(APPEND structs "${name}")
endforeach()

set(traits "// Generated from ${IDL} by OcpIdlGen.cmake. Do not edit.\n#pragma once\n")
string(APPEND traits "#include <ocp/type_support.hpp>\n#include \"${STEM}.h\"\n#include \"${STEM}PubSubTypes.h\"\n\nnamespace ocp {\n")
set(reg "// Generated from ${IDL} by OcpIdlGen.cmake. Do not edit.\n#include \"${STEM}_traits.hpp\"\n#include <ocp/type_registry.hpp>\n\nnamespace {\n")
string(APPEND reg "const char* const kIdl = R\"ocpidl(${text})ocpidl\";\n")
foreach(s IN LISTS structs)
  string(APPEND traits "template <> struct TypeSupport<::ocp::msg::${s}> {\n")
  string(APPEND traits "  using PubSubType = ::ocp::msg::${s}PubSubType;\n")
  string(APPEND traits "  static constexpr const char* kName = \"ocp::msg::${s}\";\n")
  string(APPEND traits "  static constexpr const char* kIdlFile = \"${STEM}.idl\";\n};\n")
  string(APPEND reg "const ::ocp::TypeRegistrar<::ocp::msg::${s}> kReg${s}{kIdl};\n")
endforeach()
string(APPEND traits "}  // namespace ocp\n")
string(APPEND reg "}  // namespace\n")

file(WRITE "${OUT_TRAITS}" "${traits}")
file(WRITE "${OUT_REGISTRY}" "${reg}")
