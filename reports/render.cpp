#include "reports/render.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <regex>

#include <fmt/core.h>

#include "reports/error.h"

namespace reports {

namespace {

using nlohmann::json;

std::string render_trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return std::string(s.substr(a, b - a));
}

std::vector<std::string> split_on(std::string_view s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || s[i] == sep) {
      out.push_back(render_trim(s.substr(start, i - start)));
      start = i + 1;
    }
  }
  return out;
}

/// A JSON scalar as the text a filter compares with (`[episode=300000]`).
std::string scalar_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_integer() || v.is_number_unsigned()) return v.dump();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  return v.dump();
}

/// One condition of a `[key=value,...]` selector: `key=text` (the element's value as text), `key!=text`, or a
/// number compared with `<`, `<=`, `>`, `>=` (an element whose value is not a number does not match).
struct Filter {
  std::string key, op, value;
  [[nodiscard]] bool matches(const json& e) const {
    if (!e.contains(key)) return false;
    const json& v = e[key];
    if (op == "=") return scalar_text(v) == value;
    if (op == "!=") return scalar_text(v) != value;
    if (!v.is_number()) return false;
    const double x = v.get<double>(), y = std::stod(value);
    if (op == "<") return x < y;
    if (op == "<=") return x <= y;
    if (op == ">") return x > y;
    return x >= y;
  }
};

/// `key OP value`, or nothing when `c` has no operator, no key, or a comparison's value is not a number.
std::optional<Filter> parse_filter(const std::string& c) {
  const std::size_t at = c.find_first_of("<>=!");
  if (at == std::string::npos || at == 0) return std::nullopt;
  const bool two = at + 1 < c.size() && c[at + 1] == '=' && c[at] != '=';
  Filter f{render_trim(c.substr(0, at)), c.substr(at, two ? 2 : 1), render_trim(c.substr(at + (two ? 2 : 1)))};
  if (f.op == "!" || f.key.empty()) return std::nullopt;
  if (f.op != "=" && f.op != "!=") {
    char* end = nullptr;
    (void)std::strtod(f.value.c_str(), &end);
    if (f.value.empty() || end != f.value.c_str() + f.value.size()) return std::nullopt;
  }
  return f;
}

/// What a placeholder's path has found so far: one value, or a list after `[*]`.
struct Found {
  std::vector<const json*> items;  ///< into the data set walked, which outlives it (no copies: a page has hundreds)
  bool list = false;
};

/// The key of `path` at `i` (advanced past it): up to the next `.` or `[`, or between quotes for a key
/// that holds one (`labels.'gamma-0.99'.final`).
template <typename Fail>
std::string read_key(const std::string& path, std::size_t& i, const Fail& fail) {
  if (path[i] == '\'') {
    const std::size_t close = path.find('\'', i + 1);
    if (close == std::string::npos) throw fail("a quote without its closing one");
    std::string key = path.substr(i + 1, close - i - 1);
    i = close + 1;
    if (i < path.size() && path[i] != '.' && path[i] != '[') throw fail("a quoted key must end at '.' or '['");
    return key;
  }
  std::size_t end = i;
  while (end < path.size() && path[end] != '.' && path[end] != '[') ++end;
  std::string key = path.substr(i, end - i);
  i = end;
  return key;
}

/// Walks `path` (Note [rendered pages]) from `root`.
Found walk_path(const json& root, const std::string& path) {
  Found f{{&root}, false};
  std::size_t i = 0;
  const auto fail = [&](const std::string& why) -> RenderError { return RenderError("'" + path + "': " + why); };
  while (i < path.size()) {
    if (path[i] == '.') {
      ++i;
      continue;
    }
    if (path[i] == '[') {
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos) throw fail("a '[' without its ']'");
      const std::string sel = path.substr(i + 1, close - i - 1);
      i = close + 1;
      std::vector<const json*> next;
      for (const json* list : f.items) {
        const json& item = *list;
        if (!item.is_array()) throw fail("[" + sel + "] applied to something that is not a list");
        if (sel == "*") {
          for (const json& e : item) next.push_back(&e);
        } else if (!sel.empty() && std::all_of(sel.begin(), sel.end(), [](char c) { return std::isdigit(c); })) {
          const std::size_t n = std::stoul(sel);
          if (n >= item.size()) throw fail("[" + sel + "] is past the list's " + std::to_string(item.size()));
          next.push_back(&item[n]);
        } else {
          // `[key=value,...]` takes the first element that matches, `[*key=value,...]` every one (a list).
          const bool every = !sel.empty() && sel.front() == '*';
          std::vector<Filter> conds;
          for (const std::string& c : split_on(every ? sel.substr(1) : sel, ',')) {
            const std::optional<Filter> f = parse_filter(c);
            if (!f) throw fail("[" + sel + "]: expected key=value (or key<number, key>=number, ...)");
            conds.push_back(*f);
          }
          // A key no element has is a misspelt filter, not an empty match.
          for (const Filter& kv : conds) {
            const bool somewhere = std::any_of(item.begin(), item.end(),
                                               [&](const json& e) { return e.is_object() && e.contains(kv.key); });
            if (!item.empty() && !somewhere) throw fail("no element of the list has '" + kv.key + "'");
          }
          const auto matches = [&](const json& e) {
            return e.is_object() &&
                   std::all_of(conds.begin(), conds.end(), [&](const Filter& kv) { return kv.matches(e); });
          };
          if (every) {
            for (const json& e : item) {
              if (matches(e)) next.push_back(&e);
            }
            continue;
          }
          const auto match = std::find_if(item.begin(), item.end(), matches);
          if (match == item.end()) throw fail("no element matches [" + sel + "]");
          next.push_back(&*match);
        }
      }
      f.list = f.list || (!sel.empty() && sel.front() == '*');
      f.items = std::move(next);
      continue;
    }
    const std::string key = read_key(path, i, fail);
    for (const json*& item : f.items) {
      if (!item->is_object() || !item->contains(key)) throw fail("no '" + key + "' here");
      item = &item->at(key);
    }
  }
  return f;
}

double number_of(const json& v, const std::string& what) {
  if (v.is_null()) throw RenderError(what + " is null in the data: the page cannot state it");
  if (v.is_boolean()) return v.get<bool>() ? 1.0 : 0.0;  // a condition's `== 1`
  if (!v.is_number()) throw RenderError(what + " is not a number: " + v.dump());
  return v.get<double>();
}

/// Thousands separators: 213264150 -> 213,264,150.
std::string with_commas(long long v) {
  std::string digits = std::to_string(v < 0 ? -v : v);
  std::string out;
  for (std::size_t k = 0; k < digits.size(); ++k) {
    if (k > 0 && (digits.size() - k) % 3 == 0) out += ',';
    out += digits[k];
  }
  return v < 0 ? "-" + out : out;
}

const std::regex& format_spec() {
  static const std::regex re(R"(^(\+?)\.(\d)([fe])$)");
  return re;
}

/// The value of an expression: a number, or text (a string of the data, or a formatted number).
struct Evaluated {
  std::optional<double> number;
  std::string text;
  bool formatted = false;
};

/// The text of a format step (`int`, `count`, `p`, `.3f`, `+.2e`) applied to `v`, or nothing when
/// `step` is not one.
std::optional<std::string> formatted_step(const std::string& step, double v, const std::string& expr) {
  // `+int`, `+count`: the same with the sign of a positive value (an interval's end: [-31,342, +5,343]).
  const bool signed_step = step == "+int" || step == "+count";
  const std::string whole = signed_step ? step.substr(1) : step;
  if (whole == "int" || whole == "count") {
    if (v != std::floor(v))
      throw RenderError("'" + expr + "': " + step + " of a value that is not whole: " + fmt::format("{}", v));
    const auto n = static_cast<long long>(v);
    const std::string body = whole == "int" ? fmt::format("{}", n) : with_commas(n);
    return signed_step && n > 0 ? "+" + body : body;
  }
  // A p-value as the report prints one: three decimals, "<0.001" below them.
  if (step == "p") return v < 0.001 ? std::string("<0.001") : fmt::format("{:.3f}", v);
  std::smatch m;
  if (!std::regex_match(step, m, format_spec())) return std::nullopt;
  const int decimals = m[2].str()[0] - '0';
  const std::string body = m[3] == "f" ? fmt::format("{:.{}f}", v, decimals) : fmt::format("{:.{}e}", v, decimals);
  return (m[1] == "+" && body.front() != '-') ? "+" + body : body;
}

bool is_format_step(const std::string& step) {
  return step == "int" || step == "count" || step == "+int" || step == "+count" || step == "p" ||
         std::regex_match(step, format_spec());
}

// Holm's step-down adjustment of a family of p-values, in the list's order: the k-th smallest
// becomes the largest of (n - j + 1) p_(j) over j <= k, capped at 1. A p survives Holm's
// correction at level alpha when its adjusted value is below alpha.
std::vector<double> holm_adjusted(const std::vector<double>& p) {
  std::vector<std::size_t> order(p.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<double> adjusted(p.size());
  double running = 0.0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    running = std::max(running, static_cast<double>(order.size() - k) * p[order[k]]);
    adjusted[order[k]] = std::min(1.0, running);
  }
  return adjusted;
}

Evaluated evaluate(const std::string& expr, const RenderData& data) {
  const std::vector<std::string> parts = split_on(expr, '|');
  const std::string& ref = parts.front();
  if (ref.rfind("page.", 0) == 0) {
    const auto it = data.page.find(ref.substr(5));
    if (it == data.page.end()) throw RenderError("'" + ref + "' is not one of the page's names");
    if (parts.size() > 1) throw RenderError("'" + ref + "' takes no steps");
    return {std::nullopt, it->second, true};
  }
  const auto colon = ref.find(':');
  if (colon == std::string::npos) throw RenderError("'" + ref + "': expected ID:PATH");
  const auto set = data.sets.find(ref.substr(0, colon));
  if (set == data.sets.end())
    throw RenderError("'" + ref + "': the page has no data set '" + ref.substr(0, colon) + "'");
  Found f = walk_path(set->second, ref.substr(colon + 1));
  Evaluated out;
  std::vector<double> list;
  if (f.list) {
    // A list that is only counted may hold anything (`comparisons[*where=final] | len`).
    if (parts.size() < 2 || parts[1] != "len") {
      for (const json* v : f.items) list.push_back(number_of(*v, ref));
    }
  } else if (f.items.front()->is_object() && parts.size() == 2 && render_trim(parts[1]) == "len") {
    // An object counted: its keys (`labels | len`, the labels of a report).
    out.number = static_cast<double>(f.items.front()->size());
    return out;
  } else if (f.items.front()->is_string()) {
    out.text = f.items.front()->get<std::string>();
    out.formatted = true;
  } else {
    out.number = number_of(*f.items.front(), ref);
  }
  for (std::size_t s = 1; s < parts.size(); ++s) {
    const std::string& step = parts[s];
    const auto need_list = [&] {
      if (!f.list) throw RenderError("'" + expr + "': " + step + " needs a list ([*])");
      if (list.empty() && step != "len") throw RenderError("'" + expr + "': " + step + " of an empty list");
    };
    const auto need_number = [&] {
      if (f.list) throw RenderError("'" + expr + "': reduce the list (min, max, sum, mean, len) before " + step);
      if (!out.number || out.formatted) throw RenderError("'" + expr + "': " + step + " needs a number");
    };
    if (step == "min" || step == "max" || step == "sum" || step == "mean" || step == "len") {
      need_list();
      double v = 0.0;
      if (step == "min") v = *std::min_element(list.begin(), list.end());
      if (step == "max") v = *std::max_element(list.begin(), list.end());
      if (step == "sum" || step == "mean") {
        for (double x : list) v += x;
        if (step == "mean") v /= static_cast<double>(list.size());
      }
      if (step == "len") v = static_cast<double>(f.items.size());
      out.number = v;
      f.list = false;
    } else if (step == "holm") {
      need_list();
      list = holm_adjusted(list);
    } else if (step == "x100" || step == "div1e6" || step == "div1e3" || step == "neg" || step == "abs" ||
               step == "round") {
      need_number();
      double& v = *out.number;
      v = step == "x100"     ? v * 100.0
          : step == "div1e6" ? v / 1e6
          : step == "div1e3" ? v / 1e3
          : step == "neg"    ? -v
          : step == "abs"    ? std::fabs(v)
                             : std::round(v);
    } else if (is_format_step(step)) {
      need_number();
      out.text = *formatted_step(step, *out.number, expr);
      out.formatted = true;
    } else {
      throw RenderError("'" + expr + "': unknown step '" + step + "'");
    }
  }
  if (f.list) throw RenderError("'" + expr + "': a list needs min, max, sum, mean or len");
  return out;
}

std::string text_of(const Evaluated& e, const std::string& expr) {
  if (e.formatted) return e.text;
  const double v = *e.number;
  if (v == std::floor(v) && std::fabs(v) < 1e15) return fmt::format("{}", static_cast<long long>(v));
  throw RenderError("'" + expr + "' is not a whole number: give it a format (.3f, +.2f, .2e)");
}

bool condition_holds(const std::string& cond, const RenderData& data) {
  static const char* kOps[] = {" == ", " != ", " <= ", " >= ", " < ", " > "};
  for (const char* op : kOps) {
    const auto at = cond.find(op);
    if (at == std::string::npos) continue;
    const std::string left = cond.substr(0, at), right = render_trim(cond.substr(at + std::string(op).size()));
    const Evaluated l = evaluate(left, data);
    if (!l.number || l.formatted) throw RenderError("'" + cond + "': the left side must be a number (no format)");
    double r = 0.0;
    if (right.find(':') != std::string::npos) {
      const Evaluated e = evaluate(right, data);
      if (!e.number || e.formatted) throw RenderError("'" + cond + "': the right side must be a number");
      r = *e.number;
    } else {
      std::size_t used = 0;
      try {
        r = std::stod(right, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != right.size()) throw RenderError("'" + cond + "': '" + right + "' is not a number");
    }
    const std::string o = render_trim(op);
    const double a = *l.number;
    return o == "==" ? a == r : o == "!=" ? a != r : o == "<=" ? a <= r : o == ">=" ? a >= r : o == "<" ? a < r : a > r;
  }
  throw RenderError("'" + cond + "': expected a comparison (==, !=, <, <=, >, >= with spaces around it)");
}

int line_at(std::string_view text, std::size_t pos) {
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

}  // namespace

std::string render_page(std::string_view tmpl, const RenderData& data, const std::string& what) {
  std::string out;
  std::size_t i = 0;
  const auto fail = [&](std::size_t at, const std::string& why) {
    return RenderError(fmt::format("{}:{}: {}", what, line_at(tmpl, at), why));
  };
  const auto tag_end = [&](std::size_t at) {
    const std::size_t e = tmpl.find("}}", at);
    if (e == std::string_view::npos) throw fail(at, "a '{{' without its '}}'");
    return e;
  };
  while (i < tmpl.size()) {
    const std::size_t open = tmpl.find("{{", i);
    if (open == std::string_view::npos) {
      out.append(tmpl.substr(i));
      break;
    }
    out.append(tmpl.substr(i, open - i));
    const std::size_t close = tag_end(open);
    const std::string body = render_trim(tmpl.substr(open + 2, close - open - 2));
    i = close + 2;
    try {
      if (body.rfind("#if ", 0) == 0) {
        const std::size_t endif = tmpl.find("{{/if}}", i);
        if (endif == std::string_view::npos) throw fail(open, "{{#if}} without {{/if}}");
        const std::string_view inside = tmpl.substr(i, endif - i);
        if (inside.find("{{#if") != std::string_view::npos) throw fail(open, "{{#if}} inside {{#if}}");
        const std::size_t els = inside.find("{{else}}");
        const std::string_view yes = inside.substr(0, els),
                               no = els == std::string_view::npos ? "" : inside.substr(els + 8);
        const bool holds = condition_holds(body.substr(4), data);
        out += render_page(holds ? yes : no, data, what);
        i = endif + 7;
      } else if (body == "else" || body == "/if") {
        throw fail(open, "{{" + body + "}} without {{#if}}");
      } else {
        out += text_of(evaluate(body, data), body);
      }
    } catch (const RenderError& e) {
      const std::string msg = e.what();
      if (msg.rfind(what + ":", 0) == 0) throw;
      throw fail(open, msg);
    }
  }
  return out;
}

std::vector<std::string> stray_numerals(std::string_view tmpl, const std::vector<std::string>& allowed) {
  // Blank out what is not prose: placeholders, code spans, comments, link targets.
  std::string prose(tmpl);
  const auto blank = [&](std::size_t from, std::size_t to) {
    for (std::size_t k = from; k < to && k < prose.size(); ++k) {
      if (prose[k] != '\n') prose[k] = ' ';
    }
  };
  const auto blank_between = [&](const std::string& open, const std::string& close, std::size_t keep_open) {
    std::size_t at = 0;
    while ((at = prose.find(open, at)) != std::string::npos) {
      const std::size_t end = prose.find(close, at + open.size());
      const std::size_t stop = end == std::string::npos ? prose.size() : end + close.size();
      blank(at + keep_open, stop);
      at = stop;
    }
  };
  blank_between("{{", "}}", 0);
  blank_between("<!--", "-->", 0);
  blank_between("```", "```", 0);
  blank_between("`", "`", 0);
  blank_between("](", ")", 1);
  std::vector<std::string> out;
  static const std::regex numeral(R"(\d[\d.,x]*\d|\d)");
  for (auto it = std::sregex_iterator(prose.begin(), prose.end(), numeral); it != std::sregex_iterator(); ++it) {
    const std::string n = it->str();
    if (std::find(allowed.begin(), allowed.end(), n) != allowed.end()) continue;
    out.push_back(fmt::format("{}: {}", line_at(prose, static_cast<std::size_t>(it->position())), n));
  }
  return out;
}

namespace {

/// The page's lines, each marked whether it lies in the provenance block.
std::vector<std::pair<std::string, bool>> page_lines(std::string_view page) {
  std::vector<std::pair<std::string, bool>> lines;
  bool inside = false;
  std::size_t start = 0;
  while (start <= page.size()) {
    std::size_t end = page.find('\n', start);
    if (end == std::string_view::npos) end = page.size();
    const std::string line(page.substr(start, end - start));
    if (line.find("<!-- provenance -->") != std::string::npos) inside = true;
    lines.emplace_back(line, inside);
    if (line.find("<!-- /provenance -->") != std::string::npos) inside = false;
    if (end == page.size()) break;
    start = end + 1;
  }
  return lines;
}

std::vector<std::string> numbers_in(const std::string& line) {
  static const std::regex number(R"([-+]?\d[\d,]*(\.\d+)?(e[-+]?\d+)?%?)");
  std::vector<std::string> out;
  for (auto it = std::sregex_iterator(line.begin(), line.end(), number); it != std::sregex_iterator(); ++it) {
    out.push_back(it->str());
  }
  return out;
}

}  // namespace

std::string without_provenance(std::string_view page) {
  std::string out;
  bool marked = false;
  for (const auto& [line, in_block] : page_lines(page)) {
    if (in_block) {
      if (!marked) out += "<!-- provenance -->\n";
      marked = true;
      continue;
    }
    marked = false;
    out += line + "\n";
  }
  return out;
}

std::string first_difference(std::string_view committed, std::string_view rendered) {
  std::vector<std::pair<int, std::string>> a, b;
  int n = 0;
  for (const auto& [line, in_block] : page_lines(committed)) {
    ++n;
    if (!in_block) a.emplace_back(n, line);
  }
  for (const auto& [line, in_block] : page_lines(rendered)) {
    if (!in_block) b.emplace_back(0, line);
  }
  for (std::size_t k = 0; k < std::max(a.size(), b.size()); ++k) {
    if (k >= a.size()) return fmt::format("after line {}: the rendered page goes on: '{}'", n, b[k].second);
    if (k >= b.size()) return fmt::format("line {}: the rendered page ends before '{}'", a[k].first, a[k].second);
    if (a[k].second == b[k].second) continue;
    const std::vector<std::string> na = numbers_in(a[k].second), nb = numbers_in(b[k].second);
    for (std::size_t t = 0; t < std::min(na.size(), nb.size()); ++t) {
      if (na[t] != nb[t]) {
        return fmt::format("line {}: the page says {} where its data gives {}: '{}'", a[k].first, na[t], nb[t],
                           a[k].second);
      }
    }
    return fmt::format("line {}: the page says '{}' where the rendering says '{}'", a[k].first, a[k].second,
                       b[k].second);
  }
  return "";
}

}  // namespace reports
