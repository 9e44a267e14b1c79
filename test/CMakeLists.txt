# One GoogleTest binary per layer, discovered by CTest. Golden data is read at
# run time from the repository's test/data/reference/ (found from
# MSP_SOURCE_DIR; provenance in its README.md).

# msp_test(NAME LIBS...): a test binary from every *.cpp in test/NAME/.
function(msp_test name)
  file(GLOB _src CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp")
  if(NOT _src)
    return()
  endif()
  add_executable(${name}_test ${_src} "${CMAKE_CURRENT_SOURCE_DIR}/support/reference_data.cpp")
  target_include_directories(${name}_test PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(${name}_test PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name}_test PRIVATE MSP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS ${name} ENVIRONMENT "MSP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

msp_test(autograd msp::sparse_solve nlohmann_json::nlohmann_json)
msp_test(nn msp::nn nlohmann_json::nlohmann_json)
msp_test(envs msp::envs nlohmann_json::nlohmann_json)
msp_test(io msp::io)
msp_test(selfplay msp::selfplay nlohmann_json::nlohmann_json)
# Stand-alone in a unity build (MSP_UNITY): it replaces the global operator new/delete.
set_source_files_properties(selfplay/allocation_test.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
if(NOT MSP_LIBRARIES_ONLY)
  msp_test(experiments msp::experiments nlohmann_json::nlohmann_json)
  msp_test(reports msp::reports nlohmann_json::nlohmann_json)
  # Stand-alone in a unity build: its `using namespace reports` would reach the files merged after it.
  set_source_files_properties(reports/analysis_test.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endif()

# Command-line tests: run the built `msp` binary (MSP_BINARY) in scratch folders.
file(GLOB _cli_src CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp")
if(_cli_src)
  add_executable(cli_test ${_cli_src} "${CMAKE_CURRENT_SOURCE_DIR}/support/reference_data.cpp")
  target_include_directories(cli_test PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(cli_test PRIVATE msp::io GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(cli_test PRIVATE MSP_BINARY="$<TARGET_FILE:msp>" MSP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               MSP_PROJECT_VERSION="${PROJECT_VERSION}")
  add_dependencies(cli_test msp)
  gtest_discover_tests(cli_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)
endif()

# The public-surface contract of the autograd + nn layers (issue: nn).
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/api_example_test.cpp")
  add_executable(api_example_test api_example_test.cpp)
  target_link_libraries(api_example_test PRIVATE msp::nn)
  add_test(NAME api_example COMMAND api_example_test)
  set_tests_properties(api_example PROPERTIES LABELS nn)
endif()

# Note [tuned at start]: the start-up malloc tuning of a program that never
# calls tune_allocator(), and its two ways out. Sanitizers replace malloc.
add_executable(allocator_probe tools/allocator_probe.cpp)
target_link_libraries(allocator_probe PRIVATE msp::autograd)
if(NOT MSP_SANITIZE)
  add_test(NAME allocator_start.tuned COMMAND "${CMAKE_COMMAND}" -E env --unset=GLIBC_TUNABLES --unset=MSP_MALLOC
                                              $<TARGET_FILE:allocator_probe>)
  set_tests_properties(allocator_start.tuned PROPERTIES LABELS autograd
                       PASS_REGULAR_EXPRESSION "start-up tuning: applied\na 16 MiB block: from the heap")
  add_test(NAME allocator_start.msp_malloc_default
           COMMAND "${CMAKE_COMMAND}" -E env --unset=GLIBC_TUNABLES MSP_MALLOC=default $<TARGET_FILE:allocator_probe>)
  set_tests_properties(allocator_start.msp_malloc_default PROPERTIES LABELS autograd
                       PASS_REGULAR_EXPRESSION "start-up tuning: declined \\(MSP_MALLOC=default\\)\na 16 MiB block: mmap'ed on its own")
  add_test(NAME allocator_start.glibc_tunables
           COMMAND "${CMAKE_COMMAND}" -E env GLIBC_TUNABLES= --unset=MSP_MALLOC $<TARGET_FILE:allocator_probe>)
  set_tests_properties(allocator_start.glibc_tunables PROPERTIES LABELS autograd
                       PASS_REGULAR_EXPRESSION "start-up tuning: kept GLIBC_TUNABLES\na 16 MiB block: mmap'ed on its own")
endif()

# Note [stop at the C++ standard] (autograd/cxx20.h): a consumer compiled as
# C++17 stops at one clear #error; as C++20 it compiles.
add_test(NAME cxx20_required
         COMMAND "${CMAKE_COMMAND}" -DCXX=${CMAKE_CXX_COMPILER}
                 "-DINCLUDES=${PROJECT_SOURCE_DIR};$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>"
                 -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/tools/cxx20_consumer.cpp
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/expect_cxx20_error.cmake)
set_tests_properties(cxx20_required PROPERTIES LABELS "autograd;nn")
# The same for each public header of envs/, io/ and selfplay/ included alone
# (each layer's copy of the guard, Note [one guard per root layer] in
# envs/cxx20.h), and the copies identical.
set(_cxx20_includes "${PROJECT_SOURCE_DIR}" "$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>"
                    "$<TARGET_PROPERTY:nlohmann_json::nlohmann_json,INTERFACE_INCLUDE_DIRECTORIES>")
foreach(_layer IN ITEMS envs io selfplay)
  file(GLOB _layer_headers CONFIGURE_DEPENDS RELATIVE "${PROJECT_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}/${_layer}/*.h")
  add_test(NAME cxx20_required.${_layer}
           COMMAND "${CMAKE_COMMAND}" -DCXX=${CMAKE_CXX_COMPILER} "-DINCLUDES=${_cxx20_includes}"
                   -DROOT=${PROJECT_SOURCE_DIR} "-DHEADERS=${_layer_headers}"
                   -DWORKDIR=${CMAKE_CURRENT_BINARY_DIR}/cxx20_required/${_layer}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/expect_cxx20_error.cmake)
  set_tests_properties(cxx20_required.${_layer} PROPERTIES LABELS ${_layer})
endforeach()
add_test(NAME cxx20_required.guards_identical
         COMMAND "${CMAKE_COMMAND}" -DROOT=${PROJECT_SOURCE_DIR} "-DGUARDS=autograd/cxx20.h;envs/cxx20.h;io/cxx20.h"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/expect_cxx20_error.cmake)
set_tests_properties(cxx20_required.guards_identical PROPERTIES LABELS "autograd;envs;io")

# A strict JSON / JSON Lines checker for scripts/kill-resume.sh.
add_executable(jsonl_check tools/jsonl_check.cpp)
target_link_libraries(jsonl_check PRIVATE msp::io nlohmann_json::nlohmann_json)

# The pytest suites of the Python module (test/python/, docs/python.md).
if(TARGET _msp)
  add_subdirectory(python)
endif()

if(MSP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
