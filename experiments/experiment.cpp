#include "experiments/experiment.h"

#include <algorithm>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "experiments/config_file.h"
#include "experiments/error.h"
#include "experiments/names.h"
#include "experiments/run_folder.h"
#include "io/file.h"

namespace experiments {

namespace fs = std::filesystem;

namespace {

std::string at(const std::string& file, const toml::node& n) {
  return n.source().begin.line > 0 ? fmt::format("{}:{}", file, n.source().begin.line) : file;
}

const toml::table& require_table(const toml::table& t, const char* key, const std::string& file) {
  const toml::node* n = t.get(key);
  if (n == nullptr) throw ConfigFileError(file + ": missing table [" + key + "]");
  if (!n->is_table()) throw ConfigFileError(at(file, *n) + ": '" + key + "' must be a table");
  return *n->as_table();
}

void check_keys(const toml::table& t, const std::string& prefix, const std::set<std::string>& allowed,
                const std::string& file) {
  for (const auto& [k, n] : t) {
    const std::string key(k.str());
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw ConfigFileError(at(file, n) + ": unknown key '" + prefix + key + "' (allowed: " + list + ")");
    }
  }
}

}  // namespace

namespace {

// [report] compare / baseline / solve_threshold / solve_window (read by
// `msp report`; the labels must be the experiment's own).
void parse_report_comparisons(const toml::table& rt, const std::string& file, Experiment& e) {
  std::set<std::string> labels;
  for (const auto& r : e.runs) labels.insert(r.setting);
  const auto check_label = [&](const toml::node& n, const std::string& v, const char* key) {
    if (labels.count(v) == 0) {
      std::string list;
      for (const auto& l : labels) list += (list.empty() ? "" : ", ") + l;
      throw ConfigFileError(at(file, n) + ": report." + key + " names '" + v +
                            "', which is not a label of the experiment (" + list + ")");
    }
  };
  if (const toml::node* c = rt.get("compare")) {
    if (const auto s = c->value<std::string>()) {
      if (*s != "all" && *s != "baseline") {
        throw ConfigFileError(at(file, *c) +
                              ": report.compare must be \"all\", \"baseline\" or an array of [a, b] label pairs");
      }
      e.report.compare = *s;
    } else if (const toml::array* a = c->as_array()) {
      e.report.compare = "pairs";
      for (const auto& x : *a) {
        const toml::array* pair = x.as_array();
        const auto first = pair && pair->size() == 2 ? (*pair)[0].value<std::string>() : std::nullopt;
        const auto second = pair && pair->size() == 2 ? (*pair)[1].value<std::string>() : std::nullopt;
        if (!first || !second)
          throw ConfigFileError(at(file, x) + ": report.compare entries must be [a, b] label pairs");
        check_label(x, *first, "compare");
        check_label(x, *second, "compare");
        e.report.pairs.emplace_back(*first, *second);
      }
    } else {
      throw ConfigFileError(at(file, *c) +
                            ": report.compare must be \"all\", \"baseline\" or an array of [a, b] label pairs");
    }
  }
  if (const toml::node* b = rt.get("baseline")) {
    const auto v = b->value<std::string>();
    if (!v) throw ConfigFileError(at(file, *b) + ": report.baseline must be a label");
    check_label(*b, *v, "baseline");
    e.report.baseline = *v;
  }
  if (const toml::node* t = rt.get("solve_threshold")) {
    const auto v = t->value<double>();
    if (!v) throw ConfigFileError(at(file, *t) + ": report.solve_threshold must be a number");
    e.report.solve_threshold = *v;
    e.report.has_solve_threshold = true;
  }
  if (const toml::node* w = rt.get("solve_window")) {
    const auto v = w->value<std::int64_t>();
    if (!v || *v < 1) throw ConfigFileError(at(file, *w) + ": report.solve_window must be a positive integer");
    e.report.solve_window = *v;
  }
}

}  // namespace

namespace {

/// experiment.name, or the file's stem when it is not set.
std::string experiment_name(const toml::table& ex, const fs::path& path, const std::string& file) {
  if (const toml::node* n = ex.get("name")) {
    const auto v = n->value<std::string>();
    if (!v) throw ConfigFileError(at(file, *n) + ": experiment.name must be a string");
    check_name(*v, "experiment.name", at(file, *n));
    return *v;
  }
  // The default name is the file's; a file name that is not a valid name
  // must say its name (Note [one rule for names], names.h).
  std::string name = path.stem().string();
  if (!valid_name(name)) {
    throw ConfigFileError(file + ": the file name '" + excerpt(name, 40) +
                          "' is not a valid experiment name (1 to 64 characters, an ASCII letter or digit first, then "
                          "letters, digits, '.', '_' or '-'); set experiment.name");
  }
  return name;
}

/// What [experiment] makes runs of: its settings (labels), its seeds and its
/// per-label tables.
struct RunLists {
  const toml::array* settings = nullptr;
  const toml::array* seeds = nullptr;
  const toml::table* per_setting = nullptr;  ///< [experiment.set], or null when the file has none

  /// [experiment.set.LABEL], or null.
  const toml::node* own(const std::string& label) const {
    return per_setting == nullptr ? nullptr : per_setting->get(label);
  }
};

/// The run lists of [experiment] `ex`; a ConfigFileError when one is missing,
/// empty or of the wrong type.
RunLists run_lists(const toml::table& ex, const std::string& file) {
  RunLists l;
  l.settings = ex["settings"].as_array();
  if (l.settings == nullptr || l.settings->empty()) {
    throw ConfigFileError(file + ": experiment.settings must be a non-empty array of setting names");
  }
  l.seeds = ex["seeds"].as_array();
  if (l.seeds == nullptr || l.seeds->empty()) {
    throw ConfigFileError(file + ": experiment.seeds must be a non-empty array of integers");
  }
  l.per_setting = ex["set"].as_table();
  if (ex.get("set") != nullptr && l.per_setting == nullptr) {
    throw ConfigFileError(file + ": experiment.set must be a table of per-setting tables");
  }
  return l;
}

/// The configuration of `label` (the settings entry `s`). A label is a
/// setting name, or a custom label whose [experiment.set.LABEL] table sets
/// `setting` (e.g. "memory-last-k"). The run's keys are the base keys, then
/// the label's; the last `preset` among them is applied before all of them (a
/// label's preset applies under the base keys too).
selfplay::Config label_config(const RunLists& l, const toml::node& s, const std::string& label,
                              const std::vector<Assignment>& base, const std::string& file) {
  std::vector<Assignment> keys = base;
  if (l.own(label) != nullptr) {
    const toml::table* t = l.own(label)->as_table();
    if (t == nullptr) throw ConfigFileError(file + ": experiment.set." + label + " must be a table");
    const std::vector<Assignment> own =
        toml_assignments(*t, file, {}, "file " + file + " [experiment.set." + label + "]");
    keys.insert(keys.end(), own.begin(), own.end());
  }
  selfplay::Config c = resolve(keys, file + ": setting " + label);
  if (l.own(label) == nullptr || l.own(label)->as_table()->get("setting") == nullptr) {
    try {
      c.setting = selfplay::parse_setting(label, "experiment.settings");
    } catch (const selfplay::ConfigError& err) {
      throw ConfigFileError(at(file, s) + ": " + err.what() + " (or give it a [experiment.set." + label +
                            "] table with a `setting` key)");
    }
  }
  return c;
}

/// Appends to `e` the runs of `label`, one per seed, each `c` with its seed.
void add_label_runs(Experiment& e, const toml::array& seeds, const std::string& label, const selfplay::Config& c,
                    const std::string& file) {
  std::set<std::int64_t> seen;
  for (const auto& sd : seeds) {
    const auto seed = sd.value<std::int64_t>();
    if (!seed || *seed < 0)
      throw ConfigFileError(at(file, sd) + ": experiment.seeds entries must be non-negative integers");
    if (!seen.insert(*seed).second)
      throw ConfigFileError(at(file, sd) + ": seed " + std::to_string(*seed) + " is listed twice");
    ExperimentRun r;
    r.setting = label;
    r.seed = static_cast<std::uint64_t>(*seed);
    r.name = label + "/seed-" + std::to_string(*seed);
    r.dir = fs::path("runs") / label / ("seed-" + std::to_string(*seed));
    r.config = c;
    r.config.seed = r.seed;
    try {
      r.config.validate();
    } catch (const selfplay::ConfigError& err) {
      throw ConfigFileError(file + ": run " + r.name + ": " + err.what());
    }
    e.runs.push_back(std::move(r));
  }
}

/// Appends to `e` every run of the experiment, label by label, then refuses
/// an [experiment.set.X] table whose X is no label.
void add_runs(Experiment& e, const RunLists& l, const std::vector<Assignment>& base, const std::string& file) {
  std::set<std::string> labels;
  for (const auto& s : *l.settings) {
    const auto label = s.value<std::string>();
    if (!label) throw ConfigFileError(at(file, s) + ": experiment.settings entries must be strings");
    check_name(*label, "experiment.settings entry", at(file, s));
    if (!labels.insert(*label).second)
      throw ConfigFileError(at(file, s) + ": setting '" + *label + "' is listed twice");
    add_label_runs(e, *l.seeds, *label, label_config(l, s, *label, base, file), file);
  }
  if (l.per_setting != nullptr) {
    for (const auto& [k, n] : *l.per_setting) {
      if (labels.count(std::string(k.str())) == 0) {
        throw ConfigFileError(at(file, n) + ": [experiment.set." + excerpt(k.str(), 40) +
                              "] names no label of experiment.settings (a typo?)");
      }
    }
  }
}

/// The [report] table, when the file has one (after the runs: its labels
/// must be the experiment's own).
void parse_report(const toml::table& doc, const std::string& file, Experiment& e) {
  const toml::node* rn = doc.get("report");
  if (rn == nullptr) return;
  const toml::table* rt = rn->as_table();
  if (rt == nullptr) throw ConfigFileError(at(file, *rn) + ": 'report' must be a table");
  check_keys(*rt, "report.",
             {"window", "checkpoints", "threshold", "paper", "compare", "baseline", "solve_threshold", "solve_window"},
             file);
  if (const toml::node* w = rt->get("window")) {
    const auto v = w->value<std::int64_t>();
    if (!v || *v < 1) throw ConfigFileError(at(file, *w) + ": report.window must be a positive integer");
    e.report.window = *v;
  }
  if (const toml::node* c = rt->get("checkpoints")) {
    const toml::array* a = c->as_array();
    if (a == nullptr) throw ConfigFileError(at(file, *c) + ": report.checkpoints must be an array of integers");
    for (const auto& x : *a) {
      const auto v = x.value<std::int64_t>();
      if (!v || *v < 1) throw ConfigFileError(at(file, x) + ": report.checkpoints entries must be positive integers");
      e.report.checkpoints.push_back(*v);
    }
  }
  if (const toml::node* t = rt->get("threshold")) {
    const auto v = t->value<double>();
    if (!v) throw ConfigFileError(at(file, *t) + ": report.threshold must be a number");
    e.report.threshold = *v;
    e.report.has_threshold = true;
  }
  if (const toml::node* p = rt->get("paper")) {
    const auto v = p->value<std::string>();
    if (!v || (*v != "mazebase" && *v != "acrobot" && *v != "none")) {
      throw ConfigFileError(at(file, *p) + ": report.paper must be \"mazebase\", \"acrobot\" or \"none\"");
    }
    e.report.paper = *v == "none" ? "" : *v;
  }
  parse_report_comparisons(*rt, file, e);
}

}  // namespace

Experiment load_experiment(const fs::path& path) {
  const std::string file = path.string();
  const toml::table doc = parse_toml_file(path);
  Experiment e;
  e.source = path;
  {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    e.text = ss.str();
  }
  const toml::table& ex = require_table(doc, "experiment", file);
  check_keys(ex, "experiment.", {"name", "settings", "seeds", "set"}, file);
  e.name = experiment_name(ex, path, file);
  // The base configuration: every other key of the file.
  const std::vector<Assignment> base = toml_assignments(doc, file, {"experiment", "report"});
  add_runs(e, run_lists(ex, file), base, file);
  parse_report(doc, file, e);
  return e;
}

Experiment load_experiment_dir(const fs::path& dir) {
  const fs::path f = dir / "experiment.toml";
  if (!fs::exists(f)) throw ConfigFileError(dir.string() + " is not an experiment folder (no experiment.toml)");
  return load_experiment(f);
}

namespace {

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string manifest(const Experiment& e) {
  nlohmann::ordered_json j;
  j["name"] = e.name;
  j["runs"] = nlohmann::json::array();
  for (const auto& r : e.runs) {
    nlohmann::ordered_json x;
    x["name"] = r.name;
    x["setting"] = r.setting;
    x["seed"] = r.seed;
    x["dir"] = r.dir.string();
    j["runs"].push_back(x);
  }
  return j.dump(2) + "\n";
}

// Whether `now` keeps every run of `before`: the same name, folder and
// resolved configuration (Note [experiment identity]). `now` may add runs
// (labels or seeds), never drop or change one.
bool keeps_runs(const Experiment& before, const Experiment& now) {
  for (const ExperimentRun& x : before.runs) {
    const auto y =
        std::find_if(now.runs.begin(), now.runs.end(), [&](const ExperimentRun& r) { return r.name == x.name; });
    if (y == now.runs.end() || x.dir != y->dir || x.config.identity_key_values() != y->config.identity_key_values())
      return false;
  }
  return true;
}

}  // namespace

void check_runs_inside(const Experiment& e, const fs::path& dir) {
  for (const auto& r : e.runs) {
    if (!inside(dir, dir / r.dir)) {
      throw ConfigFileError("run " + r.name + ": its folder " + excerpt((dir / r.dir).string(), 200) +
                            " resolves outside the experiment folder " + excerpt(dir.string(), 200) +
                            " (a symbolic link?); msp writes runs only inside it");
    }
  }
}

Plan plan_experiment(const Experiment& e, const fs::path& dir) {
  {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError("cannot create the experiment folder " + dir.string() + ": " + ec.message());
  }
  const fs::path copy = dir / "experiment.toml";
  bool replace_copy = !fs::exists(copy);
  if (!replace_copy && read_all(copy) != e.text) {
    // Note [experiment identity]: what must match is the runs the file
    // means (their names, folders and resolved configurations), not its
    // text: a file that lost keys now set by environment defaults, or gained
    // a comment, still resumes its folder, and so does one that adds labels
    // or seeds (a study grows). The copy is then replaced by the current
    // file, whose [report] table `msp report` reads.
    if (!keeps_runs(load_experiment(copy), e)) {
      throw InputError("experiment: " + dir.string() + " holds another experiment (" + copy.string() +
                       " has runs that " + e.source.string() +
                       " drops or configures otherwise); use another --out folder");
    }
    replace_copy = true;
  }
  // Every run folder must lie inside DIR, symlinks resolved, and every
  // existing one must mean its run's configuration, before anything is
  // written (a half-laid-out folder helps nobody).
  check_runs_inside(e, dir);
  for (const auto& r : e.runs) {
    const fs::path cfg = dir / r.dir / "config.toml";
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(cfg, ec))) continue;
    const std::string why = run_config_mismatch(dir / r.dir, r.config);
    if (!why.empty()) {
      throw InputError("experiment: run " + r.name + ": " + (dir / r.dir).string() +
                       " holds a run with a different configuration (" + why + ", " + cfg.string() +
                       "); use another --out folder or delete that run folder");
    }
  }
  if (replace_copy) io::write_text_atomically(copy, e.text);
  io::write_text_atomically(dir / "experiment.json", manifest(e));
  for (const auto& r : e.runs) prepare_run_dir(dir / r.dir, r.config);
  return Plan{e, dir};
}

}  // namespace experiments
