# Note [stop at the C++ standard] (autograd/cxx20.h), tested from a consumer:
#   cmake -DCXX=... -DINCLUDES="dir;dir" -DSOURCE=cxx20_consumer.cpp -P expect_cxx20_error.cmake
#   cmake -DCXX=... -DINCLUDES="dir;dir" -DROOT=<source dir> -DHEADERS="envs/env.h;..." -DWORKDIR=<dir>
#         [-DGUARDS="autograd/cxx20.h;envs/cxx20.h;io/cxx20.h"] -P expect_cxx20_error.cmake
# For SOURCE, and for a consumer of each of HEADERS alone (`#include "<h>"`):
# 1. -std=c++17: the compiler fails, its first error is "msp needs C++20:
#    compile with -std=c++20", and it stops there (at most that error and the
#    fatal one after it, never the cascade from ops.h).
# 2. -std=c++20: the same file compiles (so 1 fails for the right reason, and
#    the header is self-contained).
# GUARDS (Note [one guard per root layer], envs/cxx20.h): the copies of the
# guard are identical from `#if defined(_MSVC_LANG)` to `#undef MSP_CPLUSPLUS`.
set(_flags)
foreach(_dir IN LISTS INCLUDES)
  list(APPEND _flags "-I${_dir}")
endforeach()

function(expect_cxx20_stop source what)
  execute_process(COMMAND "${CXX}" -std=c++17 -fsyntax-only ${_flags} "${source}"
                  RESULT_VARIABLE _rc17 OUTPUT_VARIABLE _out17 ERROR_VARIABLE _out17)
  if(_rc17 EQUAL 0)
    message(FATAL_ERROR "-std=c++17 compiled a consumer of ${what}; it must stop at the cxx20.h #error")
  endif()
  string(REGEX MATCHALL "[^\n]*error:[^\n]*" _errors "${_out17}")
  list(LENGTH _errors _count)
  list(GET _errors 0 _first)
  if(NOT _first MATCHES "msp needs C\\+\\+20: compile with -std=c\\+\\+20")
    message(FATAL_ERROR "${what}, -std=c++17: the first error is not msp's #error but\n  ${_first}\nfull output:\n${_out17}")
  endif()
  if(_count GREATER 2)
    message(FATAL_ERROR "${what}, -std=c++17: ${_count} errors, the compilation did not stop at the #error:\n${_out17}")
  endif()
  execute_process(COMMAND "${CXX}" -std=c++20 -fsyntax-only ${_flags} "${source}"
                  RESULT_VARIABLE _rc20 OUTPUT_VARIABLE _out20 ERROR_VARIABLE _out20)
  if(NOT _rc20 EQUAL 0)
    message(FATAL_ERROR "${what}: -std=c++20 does not compile the consumer:\n${_out20}")
  endif()
  message(STATUS "${what}: -std=c++17 stops at the #error, -std=c++20 compiles")
endfunction()

if(DEFINED SOURCE)
  expect_cxx20_stop("${SOURCE}" "${SOURCE}")
endif()

if(DEFINED HEADERS)
  if(NOT HEADERS)
    message(FATAL_ERROR "HEADERS is empty: no header found to check")
  endif()
  file(MAKE_DIRECTORY "${WORKDIR}")
  foreach(_h IN LISTS HEADERS)
    string(MAKE_C_IDENTIFIER "${_h}" _id)
    set(_src "${WORKDIR}/${_id}.cpp")
    file(WRITE "${_src}" "#include \"${_h}\"\nint main() { return 0; }\n")
    expect_cxx20_stop("${_src}" "${_h} alone")
  endforeach()
endif()

if(DEFINED GUARDS)
  set(_reference "")
  foreach(_g IN LISTS GUARDS)
    file(READ "${ROOT}/${_g}" _text)
    string(FIND "${_text}" "#if defined(_MSVC_LANG)" _begin)
    string(FIND "${_text}" "#undef MSP_CPLUSPLUS" _end)
    if(_begin LESS 0 OR _end LESS 0)
      message(FATAL_ERROR "${_g}: no guard from `#if defined(_MSVC_LANG)` to `#undef MSP_CPLUSPLUS`")
    endif()
    math(EXPR _len "${_end} - ${_begin}")
    string(SUBSTRING "${_text}" ${_begin} ${_len} _guard)
    if(_reference STREQUAL "")
      set(_reference "${_guard}")
      set(_reference_file "${_g}")
    elseif(NOT _guard STREQUAL _reference)
      message(FATAL_ERROR "${_g}'s guard differs from ${_reference_file}'s:\n${_guard}\n---\n${_reference}")
    endif()
  endforeach()
  message(STATUS "the guards of ${GUARDS} are identical")
endif()
