#include "reports/reproduce.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <utility>

#include <fmt/core.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>
#include <nlohmann/json.hpp>

#include "experiments/disk.h"
#include "experiments/experiment.h"
#include "experiments/runner.h"
#include "io/file.h"
#include "io/process.h"
#include "reports/error.h"
#include "reports/render.h"
#include "reports/report.h"

namespace reports {

namespace fs = std::filesystem;

namespace {

fs::path manifest_path(const toml::table& t, const std::string& key, const std::string& where, bool required) {
  const auto v = t[key].value<std::string>();
  if (!v) {
    if (required) throw RenderError(where + ": '" + key + "' (a path relative to the repository root) is missing");
    return {};
  }
  fs::path p = fs::path(*v).lexically_normal();
  if (p.is_absolute() || p.empty() || *p.begin() == "..") {
    throw RenderError(where + ": '" + key + "' = \"" + *v + "\" must be a path inside the repository");
  }
  return p;
}

std::vector<std::string> manifest_strings(const toml::table& t, const std::string& key, const std::string& where) {
  std::vector<std::string> out;
  const toml::node* n = t.get(key);
  if (n == nullptr) return out;
  const toml::array* a = n->as_array();
  if (a == nullptr) throw RenderError(where + ": '" + key + "' must be a list of strings");
  for (const toml::node& e : *a) {
    const auto s = e.value<std::string>();
    if (!s) throw RenderError(where + ": '" + key + "' must be a list of strings");
    out.push_back(*s);
  }
  return out;
}

PageDataSet load_data_set(const toml::table& t, const std::string& where) {
  PageDataSet d;
  d.id = t["id"].value_or(std::string());
  if (d.id.empty() || d.id.find_first_of(":.|[] ") != std::string::npos) {
    throw RenderError(where + ": 'id' must be a non-empty name without ':', '.', '|', '[', ']' or spaces");
  }
  d.file = manifest_path(t, "file", where, false);
  if (!d.file.empty()) {
    if (t.contains("config") || t.contains("report") || t.contains("labels")) {
      throw RenderError(where + ": data set '" + d.id + "' has a 'file': it takes no config, report or labels");
    }
    return d;
  }
  d.config = manifest_path(t, "config", where, true);
  d.report = manifest_path(t, "report", where, true);
  d.labels = manifest_strings(t, "labels", where);
  return d;
}

nlohmann::json read_report_data(const fs::path& dir) {
  const fs::path f = dir / "report-data.json";
  if (!fs::exists(f)) {
    throw RenderError(f.string() + " is missing: it is written by `msp report` (run `msp reproduce PAGE --runs DIR`)");
  }
  auto j = nlohmann::json::parse(io::read_file(f), nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("schema", "") != "msp-report-data/1") {
    throw RenderError(f.string() + " is not report data (schema msp-report-data/1)");
  }
  return j;
}

bool label_selected(const PageDataSet& d, const std::string& label) {
  return d.labels.empty() || std::find(d.labels.begin(), d.labels.end(), label) != d.labels.end();
}

void copy_report_folder(const fs::path& from, const fs::path& to) {
  fs::create_directories(to);
  for (const char* f : {"report.md", "report-data.json"}) {
    fs::copy_file(from / f, to / f, fs::copy_options::overwrite_existing);
  }
  if (fs::exists(from / "experiment.toml")) {
    fs::copy_file(from / "experiment.toml", to / "experiment.toml", fs::copy_options::overwrite_existing);
  }
  if (fs::exists(from / "figures")) {
    fs::remove_all(to / "figures");
    fs::copy(from / "figures", to / "figures", fs::copy_options::recursive);
  }
}

}  // namespace

Manifest load_manifest(const fs::path& file, const fs::path& root) {
  toml::table t;
  try {
    t = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw RenderError(fmt::format("{}:{}: {}", file.string(), e.source().begin.line, e.description()));
  }
  Manifest m;
  m.root = root;
  const toml::array* pages = t["page"].as_array();
  if (pages == nullptr) throw RenderError(file.string() + ": no [[page]] entries");
  std::set<fs::path> seen;
  for (std::size_t i = 0; i < pages->size(); ++i) {
    const toml::table* pt = (*pages)[i].as_table();
    const std::string where = fmt::format("{}: page {}", file.string(), i + 1);
    if (pt == nullptr) throw RenderError(where + ": not a table");
    ResultsPage p;
    p.page = manifest_path(*pt, "page", where, true);
    if (!seen.insert(p.page).second) throw RenderError(where + ": " + p.page.string() + " is listed twice");
    p.tmpl = manifest_path(*pt, "template", where, false);
    p.literals = manifest_strings(*pt, "literals", where);
    if (const auto* r = (*pt)["region"].as_string()) {
      p.region = r->get();
      const bool name_ok = !p.region.empty() && std::all_of(p.region.begin(), p.region.end(), [](char c) {
        return std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '-';
      });
      if (!name_ok) throw RenderError(where + ": region must be a name of a-z, 0-9 and '-'");
      if (p.tmpl.empty()) throw RenderError(where + ": a region needs a template");
    } else if ((*pt).contains("region")) {
      throw RenderError(where + ": region must be a string");
    }
    std::set<std::string> ids;
    if (const toml::array* data = (*pt)["data"].as_array()) {
      for (const toml::node& n : *data) {
        const toml::table* dt = n.as_table();
        if (dt == nullptr) throw RenderError(where + ": [[page.data]] must be tables");
        p.data.push_back(load_data_set(*dt, where + " (" + p.page.string() + ")"));
        if (!ids.insert(p.data.back().id).second)
          throw RenderError(where + ": data id '" + p.data.back().id + "' twice");
      }
    }
    m.pages.push_back(std::move(p));
  }
  return m;
}

std::vector<const ResultsPage*> select_pages(const Manifest& m, const std::vector<std::string>& names) {
  std::vector<const ResultsPage*> out;
  if (names.empty()) {
    for (const ResultsPage& p : m.pages) out.push_back(&p);
    return out;
  }
  for (const std::string& n : names) {
    const fs::path want = fs::path(n).lexically_normal();
    const auto it = std::find_if(m.pages.begin(), m.pages.end(), [&](const ResultsPage& p) {
      return p.page == want || p.page.filename() == want || (m.root / p.page).lexically_normal() == want ||
             fs::weakly_canonical(m.root / p.page) == fs::weakly_canonical(want);
    });
    if (it == m.pages.end())
      throw RenderError("'" + n + "' is not a page of the manifest (msp reproduce --plan lists them)");
    out.push_back(&*it);
  }
  return out;
}

std::string splice_region(const std::string& page, const std::string& region, const std::string& body,
                          const std::string& what) {
  const std::string open = "<!-- msp:" + region + " -->\n", close = "<!-- /msp:" + region + " -->";
  const std::size_t a = page.find(open);
  if (a == std::string::npos) throw RenderError(what + " has no line '" + open.substr(0, open.size() - 1) + "'");
  const std::size_t b = page.find(close, a + open.size());
  if (b == std::string::npos) throw RenderError(what + " has no line '" + close + "' after its opening one");
  return page.substr(0, a + open.size()) + body + page.substr(b);
}

std::string render_from(const Manifest& m, const ResultsPage& p, const std::vector<fs::path>& report_dirs,
                        const std::map<std::string, std::string>& names) {
  if (!p.rendered()) throw RenderError(p.page.string() + " is typed by hand: it has no template yet");
  RenderData data;
  data.page = names;
  for (std::size_t i = 0; i < p.data.size(); ++i) {
    if (p.data[i].file.empty()) {
      data.sets[p.data[i].id] = read_report_data(report_dirs.at(i));
      continue;
    }
    const fs::path f = m.root / p.data[i].file;
    if (!fs::exists(f)) throw RenderError(f.string() + ": the page's data file is missing");
    auto j = nlohmann::json::parse(io::read_file(f), nullptr, false);
    if (j.is_discarded()) throw RenderError(f.string() + " is not JSON");
    data.sets[p.data[i].id] = std::move(j);
  }
  const fs::path tmpl = m.root / p.tmpl;
  if (!fs::exists(tmpl)) throw RenderError(tmpl.string() + ": the page's template is missing");
  const std::string text = io::read_file(tmpl);
  const std::vector<std::string> stray = stray_numerals(text, p.literals);
  if (!stray.empty()) {
    throw RenderError(
        fmt::format("{}:{} is a numeral outside a placeholder (type it as data, or list it in the "
                    "manifest's literals if it is a name, not a result)",
                    p.tmpl.string(), stray.front()));
  }
  std::string body = render_page(text, data, p.tmpl.string());
  if (p.region.empty()) return body;
  const fs::path page = m.root / p.page;
  if (!fs::exists(page)) throw RenderError(page.string() + ": the page whose region is rendered is missing");
  return splice_region(io::read_file(page), p.region, body, p.page.string());
}

std::vector<PageCheck> check_pages(const Manifest& m, const std::vector<const ResultsPage*>& pages) {
  std::vector<PageCheck> out;
  for (const ResultsPage* p : pages) {
    PageCheck c;
    c.page = p->page;
    c.rendered = p->rendered();
    if (c.rendered) {
      std::vector<fs::path> dirs;
      for (const PageDataSet& d : p->data) dirs.push_back(m.root / d.report);
      const std::map<std::string, std::string> names{{"commit", "-"}, {"date", "-"}, {"version", "-"}};
      try {
        const std::string rendered = render_from(m, *p, dirs, names);
        const fs::path committed = m.root / p->page;
        if (!fs::exists(committed)) {
          c.problem = committed.string() + " is missing";
        } else {
          const std::string diff = first_difference(io::read_file(committed), rendered);
          if (!diff.empty()) c.problem = p->page.string() + ":" + diff.substr(diff.find(' ') + 1);
        }
      } catch (const Error& e) {
        c.problem = e.what();
      }
    }
    out.push_back(std::move(c));
  }
  return out;
}

// Note [plan estimates]: an experiment whose report folder has no timed data
// of record yet is costed from its configuration: the most environment steps
// each run can take (experiments::max_run_env_steps: every target episode at
// its cap, every self-play episode at t_max, or the step budget), times the
// wall seconds per environment step of the measured runs of the same
// environment and kind (self-play or not) anywhere in the manifest. It is an
// upper bound in steps (episodes that end early cost less) at a rate measured
// beside other jobs, so it says "at most about"; without a measured run of
// that environment and kind it gives only the steps.

/// Wall seconds and environment steps of the measured runs of one environment and kind.
struct MeasuredRate {
  double wall_s = 0.0, env_steps = 0.0;
  std::set<std::string> experiments;
};

/// The measured rates of every data set of `m` with timed data of record, by (env, self-play).
std::map<std::pair<std::string, bool>, MeasuredRate> measured_rates(const Manifest& m) {
  std::map<std::pair<std::string, bool>, MeasuredRate> rates;
  std::set<fs::path> seen;
  for (const ResultsPage& p : m.pages) {
    for (const PageDataSet& d : p.data) {
      if (!d.file.empty() || !seen.insert(d.report).second) continue;
      if (!fs::exists(m.root / d.report / "report-data.json")) continue;
      const nlohmann::json j = read_report_data(m.root / d.report);
      const std::string env = j.value("env", "");
      for (const auto& r : j["runs"]) {
        if (!r["wall_s"].is_number() || !r["env_steps"].is_number() || r["env_steps"].get<double>() <= 0) continue;
        const std::string setting =
            j["labels"].value(r.value("label", ""), nlohmann::json::object()).value("setting", "");
        MeasuredRate& rate = rates[{env, setting != "no-selfplay"}];
        rate.wall_s += r["wall_s"].get<double>();
        rate.env_steps += r["env_steps"].get<double>();
        rate.experiments.insert(j.value("experiment", d.report.filename().string()));
      }
    }
  }
  return rates;
}

std::string plan_pages(const Manifest& m, const std::vector<const ResultsPage*>& pages) {
  std::string out;
  double total_s = 0.0, estimated_s = 0.0;
  std::size_t unmeasured = 0, estimated = 0;
  const auto rates = measured_rates(m);
  std::set<fs::path> counted;  // an experiment two pages rest on is costed once
  for (const ResultsPage* p : pages) {
    out += fmt::format("{} ({})\n", p->page.string(), p->rendered() ? "rendered from data" : "typed by hand");
    for (const PageDataSet& d : p->data) {
      if (!d.file.empty()) {
        out += fmt::format("  {}: {} (a committed data file; nothing to run)\n", d.id, d.file.string());
        continue;
      }
      const experiments::Experiment e = experiments::load_experiment(m.root / d.config);
      std::size_t runs = 0;
      for (const auto& r : e.runs) runs += label_selected(d, r.setting) ? 1 : 0;
      std::string cost = "not measured (no report-data.json)";
      const fs::path data = m.root / d.report / "report-data.json";
      if (fs::exists(data)) {
        const nlohmann::json j = read_report_data(m.root / d.report);
        double s = 0.0;
        std::size_t timed = 0;
        for (const auto& r : j["runs"]) {
          if (!label_selected(d, r.value("label", "")) || !r["wall_s"].is_number()) continue;
          s += r["wall_s"].get<double>();
          ++timed;
        }
        if (timed > 0) {
          if (counted.insert(d.config).second) total_s += s;
          cost =
              fmt::format("{:.2f} CPU-hours ({:.0f} CPU-s) measured ({} of {} runs timed)", s / 3600.0, s, timed, runs);
        } else {
          cost = "not measured (no wall times in its data)";
        }
      }
      if (cost.rfind("not measured", 0) == 0) {
        // Note [plan estimates].
        double steps = 0.0, seconds = 0.0;
        std::set<std::string> from, missing;
        for (const auto& r : e.runs) {
          if (!label_selected(d, r.setting)) continue;
          const double s = experiments::max_run_env_steps(r.config);
          steps += s;
          const auto it = rates.find({r.config.env, r.config.selfplay_enabled()});
          const std::string kind = r.config.env + (r.config.selfplay_enabled() ? " self-play" : " no-self-play");
          if (it == rates.end()) {
            missing.insert(kind);
            continue;
          }
          seconds += s * it->second.wall_s / it->second.env_steps;
          from.insert(fmt::format("{}: {}", kind, fmt::join(it->second.experiments, ", ")));
        }
        const bool first = counted.insert(d.config).second;
        if (missing.empty()) {
          cost += fmt::format(
              "; estimated at most about {:.2f} CPU-hours ({:.0f} CPU-s): at most {:.1f}M env steps from the "
              "configuration, at the seconds per step of the measured runs of {}",
              seconds / 3600.0, seconds, steps / 1e6, fmt::join(from, "; "));
          if (first) estimated_s += seconds, ++estimated;
        } else {
          cost += fmt::format("; at most {:.1f}M env steps from the configuration, not costed: no measured run of {}",
                              steps / 1e6, fmt::join(missing, ", "));
          if (first) ++unmeasured;
        }
      }
      out += fmt::format("  {}: {} ({} runs{}) -> {}: {}\n", d.id, d.config.string(), runs,
                         d.labels.empty() ? "" : ", labels " + fmt::format("{}", fmt::join(d.labels, ", ")),
                         d.report.string(), cost);
    }
  }
  out += fmt::format("In all (each experiment once): {:.2f} CPU-hours measured", total_s / 3600.0);
  if (estimated > 0) {
    out += fmt::format(", at most about {:.2f} estimated for {} experiment{} not yet measured", estimated_s / 3600.0,
                       estimated, estimated == 1 ? "" : "s");
  }
  out += unmeasured > 0 ? fmt::format(", and {} experiment{} neither measured nor costed.\n", unmeasured,
                                      unmeasured == 1 ? "" : "s")
                        : ".\n";
  return out;
}

std::map<std::string, std::string> page_names(const fs::path& root, const std::string& version) {
  std::string commit = "unknown";
  const fs::path git = io::find_on_path("git");
  if (!git.empty()) {
    const io::CommandResult r = io::run_command({git.string(), "-C", root.string(), "rev-parse", "--short=12", "HEAD"});
    if (r.code() == 0 && r.out.size() > 1) commit = r.out.substr(0, r.out.find('\n'));
  }
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char date[16];
  std::strftime(date, sizeof date, "%Y-%m-%d", &tm);
  return {{"commit", commit}, {"date", date}, {"version", version}};
}

int reproduce_pages(const Manifest& m, const std::vector<const ResultsPage*>& pages, const ReproduceOptions& o) {
  for (const ResultsPage* p : pages) {
    if (!p->rendered() && !o.data_only) {
      throw RenderError(p->page.string() +
                        " is typed by hand (no template in the manifest): it cannot be rendered yet (--data-only "
                        "makes its data of record)");
    }
  }
  bool pending = false;
  for (const ResultsPage* p : pages) {
    std::vector<fs::path> dirs;
    if (o.from_data) {
      for (const PageDataSet& d : p->data) dirs.push_back(m.root / d.report);
      const std::string page = render_from(m, *p, dirs, o.page_names);
      const fs::path to = o.page_out.empty() ? m.root / p->page : o.page_out / p->page.filename();
      if (!o.page_out.empty()) fs::create_directories(o.page_out);
      io::write_text_atomically(to, page);
      continue;
    }
    bool page_pending = false;
    for (const PageDataSet& d : p->data) {
      if (!d.file.empty()) {
        dirs.emplace_back();
        continue;
      }
      const experiments::Experiment e = experiments::load_experiment(m.root / d.config);
      experiments::ExperimentRequest req;
      req.file = m.root / d.config;
      req.out = o.runs / e.name;
      req.backend = o.backend;
      req.only = d.labels;
      req.start = o.start;
      const int code = experiments::run_experiment(req);
      if (code == experiments::kStatusInProgress || (o.backend == "slurm" && !o.start.wait)) {
        page_pending = true;
        continue;
      }
      if (code != experiments::kStatusAllDone) {
        throw RenderError(fmt::format("{}: the experiment {} ended with status {} (msp experiment status {})",
                                      p->page.string(), e.name, code, req.out.string()));
      }
      ReportOptions ro;
      ro.dir = req.out;
      ro.figures = o.figures;
      write_report(ro);
      dirs.push_back(req.out);
    }
    if (page_pending) {
      pending = true;
      continue;
    }
    if (o.data_only) {
      if (o.page_out.empty()) {
        for (std::size_t i = 0; i < p->data.size(); ++i) {
          if (p->data[i].file.empty()) copy_report_folder(dirs[i], m.root / p->data[i].report);
        }
      }
      continue;
    }
    const std::string page = render_from(m, *p, dirs, o.page_names);
    if (o.page_out.empty()) {
      for (std::size_t i = 0; i < p->data.size(); ++i) {
        if (p->data[i].file.empty()) copy_report_folder(dirs[i], m.root / p->data[i].report);
      }
      io::write_text_atomically(m.root / p->page, page);
    } else {
      fs::create_directories(o.page_out);
      io::write_text_atomically(o.page_out / p->page.filename(), page);
    }
  }
  return pending ? experiments::kStatusInProgress : 0;
}

}  // namespace reports
