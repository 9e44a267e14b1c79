# The pytest suites of the msp Python module, one CTest test per file
# (label `python`), run with Debian's /usr/bin/python3 against the module of
# this build (PYTHONPATH); test_install.py checks that that is the module
# imported (MSP_EXPECT_MODULE_DIR). scripts/check-install.sh runs
# test_install.py against `cmake --install` and the .deb.
execute_process(COMMAND "${MSP_PYTHON_EXECUTABLE}" -c "import numpy, pytest" RESULT_VARIABLE _py_test_deps
                OUTPUT_QUIET ERROR_QUIET)
if(NOT _py_test_deps EQUAL 0)
  message(WARNING "python3-numpy or python3-pytest is missing for ${MSP_PYTHON_EXECUTABLE}: the Python module's "
                  "tests are not registered (bash scripts/install-deps.sh installs them)")
  return()
endif()

set(_py_env "PYTHONPATH=${MSP_PYTHON_BUILD_DIR}" "MSP_EXPECT_MODULE_DIR=${MSP_PYTHON_BUILD_DIR}/msp"
            "PYTHONDONTWRITEBYTECODE=1")
# The command line, for the suites that read what it writes (test_pandas_logs.py).
if(TARGET msp)
  list(APPEND _py_env "MSP_BINARY=$<TARGET_FILE:msp>")
endif()
# Note [python under ASan]: a sanitized extension loaded into an
# uninstrumented interpreter needs the ASan runtime first in the process,
# and libstdc++ loaded with it (ASan's __cxa_throw interceptor must find the
# real one when it starts; python3 itself does not link libstdc++): both go
# in LD_PRELOAD. CPython's own allocations at exit are not leaks of ours, so
# LeakSanitizer is off for these tests; every other ASan and UBSan check
# stays on.
if(MSP_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  execute_process(COMMAND "${CMAKE_CXX_COMPILER}" -print-file-name=libasan.so OUTPUT_VARIABLE _asan_rt
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND "${CMAKE_CXX_COMPILER}" -print-file-name=libstdc++.so OUTPUT_VARIABLE _stdcxx
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND _py_env "LD_PRELOAD=${_asan_rt} ${_stdcxx}" "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1"
       "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endif()

file(GLOB _py_suites CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.py")
foreach(_suite ${_py_suites})
  get_filename_component(_name "${_suite}" NAME_WE)
  add_test(NAME "python.${_name}" COMMAND "${MSP_PYTHON_EXECUTABLE}" -m pytest -q -p no:cacheprovider -p no:hypothesispytest "${_suite}"
           WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
  set_tests_properties("python.${_name}" PROPERTIES LABELS python ENVIRONMENT "${_py_env}")
endforeach()
