// libFuzzer target: the golden-trace reader and replayer behind
// `msp env replay FILE` (envs::replay_trace_file), both layouts.
//
// Allowed outcomes: a report (mismatches are fine: the input is random) or
// envs::Error (ParseError names the file and the field). Anything else is a
// finding.

#include <cstdint>

#include "envs/env.h"
#include "envs/traces.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static msp_fuzz::InputFile file("fuzz_trace.json");
  try {
    const envs::ReplayReport report = envs::replay_trace_file(file.write(data, size));
    (void)report.ok();
  } catch (const envs::Error&) {
  }
  return 0;
}
