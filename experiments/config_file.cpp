#include "experiments/config_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/core.h>

#include "experiments/names.h"

namespace experiments {

namespace {

std::string where(const std::string& source, const toml::source_region& r) {
  if (r.begin.line == 0) return source;
  return fmt::format("{}:{}", source, r.begin.line);
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a decimal number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    default:
      return "a date or time";
  }
}

std::string number_text(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

// The text Config::set expects for one TOML value of the right kind.
std::string value_text(const toml::node& n, selfplay::FieldKind kind, const std::string& key, const std::string& at) {
  using selfplay::FieldKind;
  const char* expected = kind == FieldKind::Integer   ? "an integer"
                         : kind == FieldKind::Number  ? "a number"
                         : kind == FieldKind::Boolean ? "true or false"
                                                      : "a string";
  if (kind == FieldKind::String && n.is_string()) return *n.value<std::string>();
  if (kind == FieldKind::Boolean && n.is_boolean()) return *n.value<bool>() ? "true" : "false";
  if (kind == FieldKind::Integer && n.is_integer()) return std::to_string(*n.value<std::int64_t>());
  if (kind == FieldKind::Number && n.is_integer()) return std::to_string(*n.value<std::int64_t>());
  if (kind == FieldKind::Number && n.is_floating_point()) {
    const double v = *n.value<double>();
    if (!std::isfinite(v)) throw ConfigFileError(at + ": key '" + key + "' must be a finite number");
    return number_text(v);
  }
  throw ConfigFileError(at + ": key '" + key + "' must be " + expected + ", not " + type_name(n));
}

// One flattened key: checked and appended to `out`.
void add_leaf(const toml::node& node, const std::string& key, const std::string& at, std::vector<Assignment>& out,
              const std::string& origin) {
  selfplay::FieldKind kind;
  try {
    kind = selfplay::Config::field_kind(key);
  } catch (const selfplay::ConfigError&) {
    throw ConfigFileError(at + ": unknown key '" + excerpt(key) + "' (see `msp train --list-keys`)");
  }
  std::string value = value_text(node, kind, key, at);
  try {
    selfplay::Config scratch;  // checks the value here, where its line is known
    scratch.set(key, value);
  } catch (const selfplay::ConfigError& e) {
    throw ConfigFileError(at + ": " + e.what());
  }
  out.push_back({key, std::move(value), origin});
}

// Note [no recursion an input controls]: tables are walked with an explicit
// stack, depth first in each table's key order (as the recursive walk it
// replaces did), and refused beyond kMaxTomlDepth levels.
void flatten(const toml::table& root, const std::string& source, std::vector<Assignment>& out,
             const std::vector<std::string>& skip, const std::string& origin) {
  struct Frame {
    const toml::table* table;
    toml::table::const_iterator next;
    std::string prefix;
  };
  std::vector<Frame> stack;
  stack.push_back({&root, root.begin(), ""});
  while (!stack.empty()) {
    Frame& f = stack.back();
    if (f.next == f.table->end()) {
      stack.pop_back();
      continue;
    }
    const auto& [k, node] = *f.next;
    ++f.next;
    const std::string key = f.prefix.empty() ? std::string(k.str()) : f.prefix + "." + std::string(k.str());
    if (std::find(skip.begin(), skip.end(), key) != skip.end()) continue;
    const std::string at = where(source, node.source());
    if (const toml::table* sub = node.as_table()) {
      if (stack.size() >= kMaxTomlDepth) {
        throw ConfigFileError(at + ": tables nest deeper than " + std::to_string(kMaxTomlDepth) + " levels (key '" +
                              excerpt(key) + "'); msp's keys are at most a few levels deep");
      }
      stack.push_back({sub, sub->begin(), key});
      continue;
    }
    add_leaf(node, key, at, out, origin);
  }
}

// The longest dotted key (a.b.c: 3) in TOML text, outside strings and
// comments, and its line; a float or a time (1.5, 07:32:00.99) counts 2.
// toml++ builds and frees nested tables recursively, so this bound is
// checked on the text before toml++ sees it (Note [no recursion an input
// controls]).
std::pair<std::size_t, std::size_t> longest_dotted_key(std::string_view t) {
  std::size_t best = 0, best_line = 1, line = 1, chain = 0;
  bool after_segment = false, after_dot = false;
  auto segment = [&] {
    chain = after_dot ? chain + 1 : 1;
    after_dot = false;
    after_segment = true;
    if (chain > best) {
      best = chain;
      best_line = line;
    }
  };
  auto reset = [&] { chain = 0, after_dot = after_segment = false; };
  const auto bare = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  };
  std::size_t i = 0;
  while (i < t.size()) {
    const char c = t[i];
    if (c == '\n') {
      ++line;
      reset();
      ++i;
    } else if (c == '#') {
      while (i < t.size() && t[i] != '\n') ++i;
    } else if (c == ' ' || c == '\t') {
      ++i;
    } else if (c == '.') {
      if (after_segment) {
        after_dot = true;
        after_segment = false;
      } else {
        reset();
      }
      ++i;
    } else if (bare(c)) {
      while (i < t.size() && bare(t[i])) ++i;
      segment();
    } else if (c == '"' || c == '\'') {
      const bool multi = t.substr(i, 3) == std::string(3, c);
      const std::string_view close = multi ? (c == '"' ? "\"\"\"" : "\'\'\'") : (c == '"' ? "\"" : "'");
      i += multi ? 3 : 1;
      while (i < t.size()) {
        if (t[i] == '\n') {
          ++line;
          if (!multi) break;  // a malformed string: toml++ reports it
        }
        if (c == '"' && t[i] == '\\') {
          i += 2;
          continue;
        }
        if (t.substr(i, close.size()) == close) {
          i += close.size();
          break;
        }
        ++i;
      }
      segment();
    } else {
      reset();
      ++i;
    }
  }
  return {best, best_line};
}

}  // namespace

std::vector<Assignment> toml_assignments(const toml::table& table, const std::string& source,
                                         const std::vector<std::string>& skip, const std::string& origin) {
  std::vector<Assignment> out;
  flatten(table, source, out, skip, origin.empty() ? "file " + source : origin);
  return out;
}

selfplay::Config resolve(const std::vector<Assignment>& assignments, const std::string& source) {
  std::vector<std::pair<std::string, std::string>> kv;
  std::vector<std::string> origins;
  for (const Assignment& a : assignments) {
    kv.emplace_back(a.key, a.value);
    origins.push_back(a.source.empty() ? "explicit" : a.source);
  }
  try {
    return selfplay::resolve_config(kv, origins);
  } catch (const selfplay::ConfigError& e) {
    throw ConfigFileError(source + ": " + e.what());
  }
}

toml::table parse_toml_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigFileError(path.string() + ": cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (const auto [depth, line] = longest_dotted_key(text); depth > kMaxTomlDepth) {
    throw ConfigFileError(
        fmt::format("{}:{}: a dotted key of {} parts; msp reads keys of at most {} (its own are "
                    "at most a few levels deep)",
                    path.string(), line, depth, kMaxTomlDepth));
  }
  try {
    return toml::parse(text, path.string());
  } catch (const toml::parse_error& e) {
    throw ConfigFileError(
        fmt::format("{}:{}:{}: {}", path.string(), e.source().begin.line, e.source().begin.column, e.description()));
  }
}

selfplay::Config load_config_file(const std::filesystem::path& path, const std::vector<Assignment>& extra) {
  std::vector<Assignment> a = toml_assignments(parse_toml_file(path), path.string());
  a.insert(a.end(), extra.begin(), extra.end());
  selfplay::Config c = resolve(a, path.string());
  try {
    c.validate();
  } catch (const selfplay::ConfigError& e) {
    throw ConfigFileError(path.string() + ": " + e.what());
  }
  return c;
}

Assignment parse_override(const std::string& assignment, const std::string& what) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigFileError(what + " " + excerpt(assignment) + ": expected key=value");
  }
  const std::string key = assignment.substr(0, eq);
  std::string value = assignment.substr(eq + 1);
  if (value.size() >= 2 && value.front() == '"' && value.back() == '"') value = value.substr(1, value.size() - 2);
  try {
    selfplay::Config scratch;
    scratch.set(key, value);
  } catch (const selfplay::ConfigError& e) {
    throw ConfigFileError(what + ": " + e.what());
  }
  return {key, value, what};
}

void apply_override(const std::string& assignment, selfplay::Config& config) {
  const Assignment a = parse_override(assignment);
  config.set(a.key, a.value);  // cannot fail: parse_override checked it
  config.origins[a.key] = a.source;
}

std::string to_toml(const selfplay::Config& config) {
  // Group the dotted keys into tables, top-level keys first.
  std::vector<std::pair<std::string, std::string>> top;
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> tables;
  auto origin = [&](const std::string& key) {
    const auto it = config.origins.find(key);
    return it == config.origins.end() ? std::string("default") : it->second;
  };
  std::vector<std::string> order;
  for (const auto& [key, value] : config.to_key_values()) {
    const auto dot = key.rfind('.');
    const selfplay::FieldKind kind = selfplay::Config::field_kind(key);
    std::string v = value;
    if (kind == selfplay::FieldKind::Boolean) {
      // true / false, bare as TOML writes booleans
    } else if (kind == selfplay::FieldKind::String) {
      std::ostringstream q;
      q << toml::value<std::string>(value);
      v = q.str();
    } else if (kind == selfplay::FieldKind::Number && v.find_first_of(".eE") == std::string::npos &&
               v.find("inf") == std::string::npos) {
      v += ".0";  // keep it a TOML float
    }
    // A comment cannot break the value: TOML comments take no control
    // character but tab, so any in an origin (a file name) become spaces.
    std::string o = origin(key);
    for (char& ch : o) {
      if ((static_cast<unsigned char>(ch) < 0x20 && ch != '\t') || ch == 0x7f) ch = ' ';
    }
    v += "  # " + o;
    if (dot == std::string::npos) {
      top.emplace_back(key, v);
    } else {
      const std::string table = key.substr(0, dot);
      if (!tables.count(table)) order.push_back(table);
      tables[table].emplace_back(key.substr(dot + 1), v);
    }
  }
  std::ostringstream out;
  out << "# msp resolved configuration: every field, defaults included; each comment says where\n"
         "# the value came from (default < env default < preset < file < --set).\n";
  for (const auto& [k, v] : top) out << k << " = " << v << "\n";
  for (const auto& t : order) {
    out << "\n[" << t << "]\n";
    for (const auto& [k, v] : tables[t]) out << k << " = " << v << "\n";
  }
  return out.str();
}

}  // namespace experiments
