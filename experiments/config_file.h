#pragma once
/// Reading and writing selfplay::Config as TOML (toml++), and `--set`
/// overrides. Keys are the dotted keys of Config::to_key_values(): a TOML
/// table `[network]` with `features = 50` is the key `network.features`.
/// A top-level `preset = "reference-code"` is applied before every other
/// key, wherever it is written, so explicit keys override the preset.
/// Nothing is silently ignored: an unknown key, a value of the wrong type or
/// out of range is a ConfigFileError naming the file, the line, the key and
/// what is allowed.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "experiments/error.h"
#include "selfplay/config.h"

namespace experiments {

/// The deepest nesting of TOML tables and the longest dotted key that msp
/// reads (Note [no recursion an input controls], config_file.cpp); deeper
/// input is a ConfigFileError (exit 2). msp's own keys are at most three
/// levels deep ([experiment.set.LABEL] with `memory.kind` in it: five).
inline constexpr std::size_t kMaxTomlDepth = 32;

/// One explicit `key = value` (the value as selfplay::Config::set takes it)
/// and where it was written ("file configs/x.toml", "--set"): the origin
/// `--print-config` and a run's config.toml show for it.
struct Assignment {
  std::string key;
  std::string value;
  std::string source;
};

/// Every key of `table`, flattened to dotted keys (TOML keys are unique, so
/// their order does not matter), each checked: a known key with a value of
/// its kind that Config::set accepts.
/// `source` names the file in messages; keys listed in `skip` (e.g. an
/// experiment's own table) are left to the caller. Each assignment's origin
/// is `origin`, or "file <source>" when empty.
std::vector<Assignment> toml_assignments(const toml::table& table, const std::string& source,
                                         const std::vector<std::string>& skip = {}, const std::string& origin = {});

/// One checked `key=value` override (the value as it would be written in
/// TOML, quotes optional for strings); `what` names it in messages
/// ("--set").
Assignment parse_override(const std::string& assignment, const std::string& what = "--set");

/// Applies one `key=value` override to `config` now (Config::set: a
/// `preset` overwrites the fields it covers at once); ConfigFileError for a
/// bad key or value. `msp train` instead collects overrides with
/// parse_override and resolves them with resolve(), preset first.
void apply_override(const std::string& assignment, selfplay::Config& config);

/// selfplay::resolve_config with its errors as ConfigFileError prefixed by
/// `source`: the environment's defaults, the preset over them, then every
/// explicit key (Notes [environment defaults] and [presets] in
/// selfplay/config.cpp), each value's origin recorded. Not validated.
selfplay::Config resolve(const std::vector<Assignment>& assignments, const std::string& source);

/// Parses a TOML file; ConfigFileError with the file, line and column of a
/// syntax error, or when the file cannot be read.
toml::table parse_toml_file(const std::filesystem::path& path);

/// Reads a config file (its `preset`, then its keys, then `extra` over
/// both), then validates it.
selfplay::Config load_config_file(const std::filesystem::path& path, const std::vector<Assignment>& extra = {});

/// The resolved configuration (every field, defaults included) as TOML text
/// that load_config_file reads back to the same Config; each value carries
/// its origin in a comment (`# env default (acrobot)`, `# --set`, ...).
std::string to_toml(const selfplay::Config& config);

}  // namespace experiments
