#include "bin/experiment.h"

#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include <fmt/core.h>

#include "bin/config_file.h"

namespace msp_cli {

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
      throw ConfigFileError(at(file, n) + ": report." + key + " names '" + v + "', which is not a label of the experiment (" +
                            list + ")");
    }
  };
  if (const toml::node* c = rt.get("compare")) {
    if (const auto s = c->value<std::string>()) {
      if (*s != "all" && *s != "baseline") {
        throw ConfigFileError(at(file, *c) + ": report.compare must be \"all\", \"baseline\" or an array of [a, b] label pairs");
      }
      e.report.compare = *s;
    } else if (const toml::array* a = c->as_array()) {
      e.report.compare = "pairs";
      for (const auto& x : *a) {
        const toml::array* pair = x.as_array();
        const auto first = pair && pair->size() == 2 ? (*pair)[0].value<std::string>() : std::nullopt;
        const auto second = pair && pair->size() == 2 ? (*pair)[1].value<std::string>() : std::nullopt;
        if (!first || !second) throw ConfigFileError(at(file, x) + ": report.compare entries must be [a, b] label pairs");
        check_label(x, *first, "compare");
        check_label(x, *second, "compare");
        e.report.pairs.emplace_back(*first, *second);
      }
    } else {
      throw ConfigFileError(at(file, *c) + ": report.compare must be \"all\", \"baseline\" or an array of [a, b] label pairs");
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
  e.name = ex["name"].value_or(path.stem().string());

  // The base configuration: every other key of the file.
  const std::vector<Assignment> base = toml_assignments(doc, file, {"experiment", "report"});

  const toml::array* settings = ex["settings"].as_array();
  if (settings == nullptr || settings->empty()) {
    throw ConfigFileError(file + ": experiment.settings must be a non-empty array of setting names");
  }
  const toml::array* seeds = ex["seeds"].as_array();
  if (seeds == nullptr || seeds->empty()) {
    throw ConfigFileError(file + ": experiment.seeds must be a non-empty array of integers");
  }
  const toml::table* per_setting = ex["set"].as_table();
  if (ex.get("set") != nullptr && per_setting == nullptr) {
    throw ConfigFileError(file + ": experiment.set must be a table of per-setting tables");
  }
  std::set<std::string> labels;
  for (const auto& s : *settings) {
    const auto label = s.value<std::string>();
    if (!label) throw ConfigFileError(at(file, s) + ": experiment.settings entries must be strings");
    if (!labels.insert(*label).second) throw ConfigFileError(at(file, s) + ": setting '" + *label + "' is listed twice");
    // A label is a setting name, or a custom label whose [experiment.set.LABEL]
    // table sets `setting` (e.g. "memory-last-k"). The run's keys are the
    // base keys, then the label's; the last `preset` among them is applied
    // before all of them (a label's preset applies under the base keys too).
    std::vector<Assignment> keys = base;
    if (per_setting != nullptr && per_setting->get(*label) != nullptr) {
      const toml::table* t = per_setting->get(*label)->as_table();
      if (t == nullptr) throw ConfigFileError(file + ": experiment.set." + *label + " must be a table");
      const std::vector<Assignment> own = toml_assignments(*t, file);
      keys.insert(keys.end(), own.begin(), own.end());
    }
    selfplay::Config c = resolve(keys, file + ": setting " + *label);
    if (per_setting == nullptr || per_setting->get(*label) == nullptr ||
        per_setting->get(*label)->as_table()->get("setting") == nullptr) {
      try {
        c.setting = selfplay::parse_setting(*label, "experiment.settings");
      } catch (const selfplay::ConfigError& err) {
        throw ConfigFileError(at(file, s) + ": " + err.what() +
                              " (or give it a [experiment.set." + *label + "] table with a `setting` key)");
      }
    }
    std::set<std::int64_t> seen;
    for (const auto& sd : *seeds) {
      const auto seed = sd.value<std::int64_t>();
      if (!seed || *seed < 0) throw ConfigFileError(at(file, sd) + ": experiment.seeds entries must be non-negative integers");
      if (!seen.insert(*seed).second) throw ConfigFileError(at(file, sd) + ": seed " + std::to_string(*seed) + " is listed twice");
      ExperimentRun r;
      r.setting = *label;
      r.seed = static_cast<std::uint64_t>(*seed);
      r.name = *label + "/seed-" + std::to_string(*seed);
      r.dir = fs::path("runs") / *label / ("seed-" + std::to_string(*seed));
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

  if (const toml::node* rn = doc.get("report")) {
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
  return e;
}

Experiment load_experiment_dir(const fs::path& dir) {
  const fs::path f = dir / "experiment.toml";
  if (!fs::exists(f)) throw ConfigFileError(dir.string() + " is not an experiment folder (no experiment.toml)");
  return load_experiment(f);
}

}  // namespace msp_cli
