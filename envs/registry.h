#pragma once
/// The explicit environment registry: `envs::make("acrobot", options)`.
/// Registration is explicit (`register_builtin_envs()`, called by `make` and
/// `names` on first use), never a static initializer the linker may drop.

#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"

namespace envs {

using EnvFactory = std::function<std::unique_ptr<Env>(const EnvOptions&)>;

/// Adds a factory under `name`; throws Error if the name is taken.
/// `options` is a one-line summary of its EnvOptions keys (`msp env list`).
void register_env(const std::string& name, const std::string& description, EnvFactory factory,
                  const std::string& options = "");

/// Registers acrobot, cartpole, mountaincar and mazebase-lightkey (idempotent).
void register_builtin_envs();

/// Builds a registered environment; throws Error naming the known ones if
/// `name` is unknown, InvalidOption for bad options.
std::unique_ptr<Env> make(const std::string& name, const EnvOptions& options = {});

/// Registered names, sorted.
std::vector<std::string> names();
/// The one-line description given at registration.
std::string description(const std::string& name);
/// The one-line summary of the options given at registration (may be empty).
std::string options_help(const std::string& name);

}  // namespace envs
