find_package(benchmark REQUIRED)
# msp_bench(NAME LIBS...): a Google Benchmark binary from test/bench/NAME_bench.cpp.
function(msp_bench name)
  add_executable(${name}_bench ${name}_bench.cpp)
  target_link_libraries(${name}_bench PRIVATE ${ARGN} benchmark::benchmark benchmark::benchmark_main)
  # Smoke mode in CI: each benchmark runs briefly; no timing is asserted.
  add_test(NAME bench_smoke_${name} COMMAND ${name}_bench --benchmark_min_time=0.01)
  set_tests_properties(bench_smoke_${name} PROPERTIES LABELS bench)
endfunction()

file(GLOB _benches CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp")
foreach(_b IN LISTS _benches)
  get_filename_component(_n "${_b}" NAME_WE)
  string(REGEX REPLACE "_bench$" "" _n "${_n}")
  if(_n STREQUAL "autograd")
    msp_bench(${_n} msp::autograd)
  elseif(_n STREQUAL "envs")
    msp_bench(${_n} msp::envs)
  else()
    msp_bench(${_n} msp::selfplay msp::nn msp::envs)
  endif()
endforeach()

# The profile's arithmetic (bench/profile/step_costs.py, docs/performance.md
# "Where the trainer's time goes") on two synthetic callgrind profiles with
# known costs; skipped (77) where valgrind's callgrind_annotate is missing.
add_test(NAME profile_step_costs COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/bench/profile/step_costs.py"
                                         --self-test)
set_tests_properties(profile_step_costs PROPERTIES LABELS bench SKIP_RETURN_CODE 77)
# The time profile's grouping (bench/profile/time_shares.py, docs/performance.md
# "Where the time goes, by time") on a synthetic perf listing with known shares.
add_test(NAME profile_time_shares COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/bench/profile/time_shares.py"
                                          --self-test)
set_tests_properties(profile_time_shares PROPERTIES LABELS bench)
