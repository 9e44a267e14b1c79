// libFuzzer target: the TOML configuration loaders, through the entry points
// `msp` calls: load_config_file (`msp train --config`, incl. validation),
// load_experiment (`msp experiment FILE`, every run validated) and
// apply_override (`msp train --set`, one per input line containing '=').
//
// Allowed outcomes: success or experiments::ConfigFileError (selfplay::ConfigError
// from --set is wrapped in it too). Anything else is a finding.

#include <cstdint>
#include <string>

#include "experiments/config_file.h"
#include "experiments/experiment.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static msp_fuzz::InputFile file("fuzz_config.toml");
  const auto& path = file.write(data, size);
  try {
    experiments::load_config_file(path);
  } catch (const experiments::ConfigFileError&) {
  }
  try {
    experiments::load_experiment(path);
  } catch (const experiments::ConfigFileError&) {
  }
  const std::string text(reinterpret_cast<const char*>(data), size);
  selfplay::Config config;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(begin, end - begin);
    if (line.find('=') != std::string::npos) {
      try {
        experiments::apply_override(line, config);
      } catch (const experiments::ConfigFileError&) {
      }
    }
    begin = end + 1;
  }
  return 0;
}
