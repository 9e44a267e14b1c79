#include "envs/registry.h"

#include <map>
#include <mutex>

#include "envs/acrobot.h"
#include "envs/cartpole.h"
#include "envs/mazebase_lightkey.h"
#include "envs/mountaincar.h"

namespace envs {

namespace {

struct Entry {
  std::string description;
  EnvFactory factory;
  std::string options;
};

// Note [registry statics]: the table and its mutex are function-local statics,
// so they are constructed on first use. Code that runs during static
// initialisation (a test parameterised over names(), say) is then safe from
// the initialisation-order fiasco.
struct Registry {
  std::mutex mutex;
  std::map<std::string, Entry> entries;
};

Registry& registry() {
  static Registry r;
  return r;
}

void add_entry(const std::string& name, const std::string& description, EnvFactory factory,
               const std::string& options = "") {
  if (name.empty()) throw Error("register_env: the name must not be empty");
  if (!factory) throw Error("register_env: the factory for '" + name + "' is empty");
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  if (!r.entries.emplace(name, Entry{description, std::move(factory), options}).second) {
    throw Error("register_env: an environment named '" + name + "' is already registered");
  }
}

template <class E>
EnvFactory factory_of() {
  return [](const EnvOptions& options) -> std::unique_ptr<Env> { return std::make_unique<E>(options); };
}

std::string known_names(const Registry& r) {
  std::string out;
  for (const auto& [name, entry] : r.entries) out += (out.empty() ? "" : ", ") + name;
  return out;
}

}  // namespace

void register_builtin_envs() {
  static std::once_flag once;
  std::call_once(once, [] {
    // The built-in environments, one line each. To add one, include its
    // header above and add a line here (add_entry, not register_env: this runs
    // inside call_once, and register_env would call it again).
    add_entry("acrobot", "Acrobot-v1 (gym 0.10.5): swing the tip of a two-link pendulum above the bar",
              factory_of<Acrobot>(), "max_steps=N (500; 0 = no cap)");
    add_entry("cartpole", "CartPole-v1 (gym 0.10.5): keep a pole upright by pushing its cart", factory_of<CartPole>(),
              "max_steps=N (500; 0 = no cap)");
    add_entry("mountaincar", "MountainCar-v0 (gym 0.10.5): rock an under-powered car up to the flag",
              factory_of<MountainCar>(),
              "max_steps=N (200; 0 = no cap), reward=gym|sparse (gym: -1 a step; sparse: 1 at the flag, else 0)");
    add_entry("mazebase-lightkey",
              "MazeBase LightKey (Python MazeBase 3e50545): open the door with the switch, reach the goal",
              make_mazebase_lightkey,
              "width=N, height=N (10), max_steps=N (0 = no cap), fix_door_features=BOOL (false), "
              "block_pct=P, water_pct=P (0.1), goal_side=any|far (any: Python MazeBase; far: the goal "
              "always across the wall from the agent)");
  });
}

void register_env(const std::string& name, const std::string& description, EnvFactory factory,
                  const std::string& options) {
  register_builtin_envs();  // so a user name can never shadow a built-in one
  add_entry(name, description, std::move(factory), options);
}

std::unique_ptr<Env> make(const std::string& name, const EnvOptions& options) {
  register_builtin_envs();
  EnvFactory factory;
  {
    Registry& r = registry();
    std::lock_guard<std::mutex> lock(r.mutex);
    auto it = r.entries.find(name);
    if (it == r.entries.end()) {
      throw Error("make: unknown environment '" + name + "' (known: " + known_names(r) + ")");
    }
    factory = it->second.factory;
  }
  // The factory runs outside the lock, so a factory may itself call make().
  return factory(options);
}

std::vector<std::string> names() {
  register_builtin_envs();
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> out;
  out.reserve(r.entries.size());
  for (const auto& [name, entry] : r.entries) out.push_back(name);
  return out;  // std::map keeps them sorted
}

std::string description(const std::string& name) {
  register_builtin_envs();
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  auto it = r.entries.find(name);
  if (it == r.entries.end()) {
    throw Error("description: unknown environment '" + name + "' (known: " + known_names(r) + ")");
  }
  return it->second.description;
}

std::string options_help(const std::string& name) {
  register_builtin_envs();
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  auto it = r.entries.find(name);
  if (it == r.entries.end()) {
    throw Error("options_help: unknown environment '" + name + "' (known: " + known_names(r) + ")");
  }
  return it->second.options;
}

}  // namespace envs
