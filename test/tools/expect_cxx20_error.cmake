# Note [stop at the C++ standard] (autograd/cxx20.h), tested from a consumer:
#   cmake -DCXX=... -DINCLUDES="dir;dir" -DSOURCE=cxx20_consumer.cpp -P expect_cxx20_error.cmake
# 1. -std=c++17: the compiler fails, its first error is "msp needs C++20:
#    compile with -std=c++20", and it stops there (at most that error and the
#    fatal one after it, never the cascade from ops.h).
# 2. -std=c++20: the same file compiles (so 1 fails for the right reason).
set(_flags)
foreach(_dir IN LISTS INCLUDES)
  list(APPEND _flags "-I${_dir}")
endforeach()

execute_process(COMMAND "${CXX}" -std=c++17 -fsyntax-only ${_flags} "${SOURCE}"
                RESULT_VARIABLE _rc17 OUTPUT_VARIABLE _out17 ERROR_VARIABLE _out17)
if(_rc17 EQUAL 0)
  message(FATAL_ERROR "-std=c++17 compiled a consumer of nn/nn.h; it must stop at autograd/cxx20.h's #error")
endif()
string(REGEX MATCHALL "[^\n]*error:[^\n]*" _errors "${_out17}")
list(LENGTH _errors _count)
list(GET _errors 0 _first)
if(NOT _first MATCHES "msp needs C\\+\\+20: compile with -std=c\\+\\+20")
  message(FATAL_ERROR "-std=c++17: the first error is not msp's #error but\n  ${_first}\nfull output:\n${_out17}")
endif()
if(_count GREATER 2)
  message(FATAL_ERROR "-std=c++17: ${_count} errors, the compilation did not stop at the #error:\n${_out17}")
endif()
message(STATUS "-std=c++17: stopped at: ${_first}")

execute_process(COMMAND "${CXX}" -std=c++20 -fsyntax-only ${_flags} "${SOURCE}"
                RESULT_VARIABLE _rc20 OUTPUT_VARIABLE _out20 ERROR_VARIABLE _out20)
if(NOT _rc20 EQUAL 0)
  message(FATAL_ERROR "-std=c++20 does not compile the consumer:\n${_out20}")
endif()
message(STATUS "-std=c++20: compiles")
