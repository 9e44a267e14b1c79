# libFuzzer targets (MSP_FUZZ=ON, clang only): each feeds random bytes to one
# real loader under AddressSanitizer + UndefinedBehaviorSanitizer (set for
# every target by the top CMakeLists.txt). scripts/fuzz.sh builds and runs them.

function(msp_fuzz_target name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_include_directories(${name} PRIVATE "${PROJECT_SOURCE_DIR}/test")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

msp_fuzz_target(fuzz_checkpoint)
target_link_libraries(fuzz_checkpoint PRIVATE msp::selfplay msp::nn ZLIB::ZLIB)

# The configuration loaders, from the experiments library.
msp_fuzz_target(fuzz_config)
target_link_libraries(fuzz_config PRIVATE msp::experiments)

msp_fuzz_target(fuzz_trace)
target_link_libraries(fuzz_trace PRIVATE msp::envs)

msp_fuzz_target(fuzz_mazebase_items)
target_link_libraries(fuzz_mazebase_items PRIVATE msp::envs nlohmann_json::nlohmann_json)

# The seed corpora, from real files (an ordinary program, no fuzzer main).
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_include_directories(fuzz_seeds PRIVATE "${PROJECT_SOURCE_DIR}/test")
target_link_libraries(fuzz_seeds PRIVATE msp::selfplay msp::nn nlohmann_json::nlohmann_json)

# Note [fuzz replay tests]: the `fuzz` test preset (ctest --preset fuzz) runs
# each target once over its committed corpus and saved regressions
# (-runs=0: every input executed, no mutation), so a change that makes a
# known input crash, leak or trip a sanitizer fails without a fuzzing run.
foreach(t fuzz_checkpoint fuzz_config fuzz_trace fuzz_mazebase_items)
  set(_dirs "${PROJECT_SOURCE_DIR}/test/fuzz/corpus/${t}")
  if(EXISTS "${PROJECT_SOURCE_DIR}/test/fuzz/regressions/${t}")
    list(APPEND _dirs "${PROJECT_SOURCE_DIR}/test/fuzz/regressions/${t}")
  endif()
  add_test(NAME fuzz_replay.${t} COMMAND ${t} -runs=0 -max_len=1048576 -rss_limit_mb=2048 ${_dirs})
  set_tests_properties(fuzz_replay.${t} PROPERTIES LABELS fuzz
                       ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endforeach()
