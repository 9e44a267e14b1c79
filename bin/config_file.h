#pragma once
/// Reading and writing selfplay::Config as TOML (toml++), and `--set`
/// overrides. Keys are the dotted keys of Config::to_key_values(): a TOML
/// table `[network]` with `features = 50` is the key `network.features`.
/// Nothing is silently ignored: an unknown key, a value of the wrong type or
/// out of range is a ConfigFileError naming the file, the line, the key and
/// what is allowed.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "selfplay/config.h"

namespace msp_cli {

/// Bad configuration input (exit code 2).
class ConfigFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Applies every key of `table` (flattened to dotted keys) to `config`.
/// `source` names the file in messages; keys listed in `skip` (e.g. an
/// experiment's own table) are left to the caller.
void apply_toml(const toml::table& table, const std::string& source, selfplay::Config& config,
                const std::vector<std::string>& skip = {});

/// Parses a TOML file; ConfigFileError with the file, line and column of a
/// syntax error, or when the file cannot be read.
toml::table parse_toml_file(const std::filesystem::path& path);

/// Reads a config file over the defaults, then validates it.
selfplay::Config load_config_file(const std::filesystem::path& path);

/// Applies one `key=value` override (the value as it would be written in
/// TOML, quotes optional for strings).
void apply_override(const std::string& assignment, selfplay::Config& config);

/// The resolved configuration (every field, defaults included) as TOML text
/// that load_config_file reads back to the same Config.
std::string to_toml(const selfplay::Config& config);

}  // namespace msp_cli
