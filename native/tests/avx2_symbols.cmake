# ctest avx2_object_defines_only_its_entry_points: lists the external symbols that the *_avx2
# objects of the io archive (brdfmix_io, which holds the AVX2 kernel) define (nm -C) and fails on any but their declared entry points.
# A weak symbol (W/V, an inline or template function or a std/Eigen instantiation) compiled with
# -mavx2 is an ODR hazard: the linker keeps one copy for the whole program, possibly this one.
# Usage: cmake -DNM=nm -DARCHIVE=libbrdfmix_io.a -P avx2_symbols.cmake
# Names without their parameter lists (std::size_t demangles differently across platforms).
set(allowed "brdfmix::nbrdf_avx2_built" "brdfmix::nbrdf_forward_avx2" "brdfmix::nbrdf_expm1_avx2")
execute_process(COMMAND ${NM} -A -C --defined-only --extern-only ${ARCHIVE} OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed on ${ARCHIVE}")
endif()
string(REPLACE "\n" ";" lines "${out}")
set(seen 0)
set(bad "")
foreach(line IN LISTS lines)
  # GNU nm -A: "archive:member: address type name"
  if(line MATCHES "_avx2\\.[^:]*\\.o(bj)?:[ ]*[0-9a-fA-F]* ([A-Za-z]) (.*)$")
    set(type "${CMAKE_MATCH_2}")
    set(name "${CMAKE_MATCH_3}")
    string(REGEX REPLACE "\\(.*$" "" name "${name}")
    math(EXPR seen "${seen} + 1")
    list(FIND allowed "${name}" at)
    if(at EQUAL -1 OR NOT type STREQUAL "T")
      string(APPEND bad "  ${type} ${name}\n")
    endif()
  endif()
endforeach()
if(seen EQUAL 0)
  message(FATAL_ERROR "no symbol of an *_avx2 object found in ${ARCHIVE} (was it renamed?)")
endif()
if(bad)
  message(FATAL_ERROR "the AVX2 objects define symbols other than their entry points (ODR hazard):\n${bad}")
endif()
message(STATUS "${seen} symbols, all declared entry points")
