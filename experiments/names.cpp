#include "experiments/names.h"

#include <algorithm>
#include <cstring>
#include <system_error>

#include <fmt/core.h>

#include "experiments/error.h"

namespace experiments {

namespace fs = std::filesystem;

namespace {

bool name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-';
}

bool alnum(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'); }

void escape_into(std::string& out, unsigned char c) {
  switch (c) {
    case '\n':
      out += "\\n";
      return;
    case '\r':
      out += "\\r";
      return;
    case '\t':
      out += "\\t";
      return;
    default:
      break;
  }
  if (c < 0x20 || c >= 0x7f) {
    out += fmt::format("\\x{:02x}", c);
  } else {
    out += static_cast<char>(c);
  }
}

}  // namespace

bool valid_name(std::string_view s) {
  return !s.empty() && s.size() <= kMaxNameLength && alnum(s.front()) && std::all_of(s.begin(), s.end(), name_char);
}

void check_name(std::string_view value, const std::string& key, const std::string& at) {
  if (valid_name(value)) return;
  throw ConfigFileError(at + ": " + key + " '" + excerpt(value, 40) +
                        "' is not a valid name: it becomes a folder name, so it must be 1 to 64 characters, an ASCII "
                        "letter or digit first, then letters, digits, '.', '_' or '-'");
}

std::string excerpt(std::string_view s, std::size_t max) {
  std::string out;
  std::size_t shown = 0;
  for (; shown < s.size() && out.size() < max; ++shown) escape_into(out, static_cast<unsigned char>(s[shown]));
  if (shown < s.size()) out += fmt::format("... ({} bytes)", s.size());
  return out;
}

std::string one_line(std::string_view message, std::size_t max) {
  std::string out;
  std::size_t k = 0;
  for (; k < message.size() && out.size() < max; ++k) escape_into(out, static_cast<unsigned char>(message[k]));
  if (k < message.size()) out += fmt::format("... (message cut at {} of {} bytes)", k, message.size());
  return out;
}

bool inside(const fs::path& root, const fs::path& p) {
  std::error_code ec;
  const fs::path r = fs::weakly_canonical(fs::absolute(root), ec);
  if (ec) return false;
  const fs::path q = fs::weakly_canonical(fs::absolute(p), ec);
  if (ec) return false;
  auto ri = r.begin();
  auto qi = q.begin();
  for (; ri != r.end(); ++ri, ++qi) {
    if (ri->empty()) continue;  // a trailing separator
    if (qi == q.end() || *ri != *qi) return false;
  }
  return true;
}

std::string sh_quote(std::string_view s) {
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return alnum(c) || std::strchr("/._-+=:,@%", c) != nullptr;
  });
  if (plain) return std::string(s);
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string sbatch_word(std::string_view s, const std::string& what) {
  bool plain = !s.empty();
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      throw ConfigFileError(what + " '" + excerpt(s, 60) +
                            "' holds a control character, which an #SBATCH line of the job script cannot carry");
    }
    plain = plain && (alnum(c) || std::strchr("/._-+=:,@%", c) != nullptr);
  }
  if (plain) return std::string(s);
  // Note [sbatch quoting]: Slurm 22.05 (Debian 12) does not take a backslash
  // as an escape outside quotes, newer sbatch does; both group a double-
  // quoted word, with \" and \\ as escapes inside it, white space and '#'
  // included (checked against the real sbatch by scripts/check-slurm.sh).
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string slurm_literal_pattern(std::string_view s, const std::string& what) {
  if (s.find('\\') != std::string_view::npos) {
    throw ConfigFileError(what + " '" + excerpt(s, 60) +
                          "' holds a backslash, which turns off Slurm's %A/%a file name patterns");
  }
  std::string out;
  for (char c : s) {
    out += c;
    if (c == '%') out += '%';
  }
  return out;
}

std::string comment_text(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) c = '?';
  }
  return out;
}

}  // namespace experiments
