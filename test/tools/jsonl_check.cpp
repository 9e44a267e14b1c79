// jsonl_check: checks the files of a run folder the way a strict reader
// would, for scripts/kill-resume.sh (a fresh Debian has neither python3 nor jq).
//
//   jsonl_check [--finished] FILE...
//
// A FILE ending in .jsonl must consist of lines that are each one JSON
// object terminated by '\n'; one ending in .jsonl.zst is read as its
// decompressed text (io/zstd.h: whole frames, each checksum verified), and
// bytes after its last complete frame are a torn tail as an unterminated
// line is. Any other FILE must be one JSON document.
// Missing files are skipped (a run killed early has not written them yet).
// An unterminated last line of a .jsonl file (SIGKILL inside a multi-page
// write(2), see Note [append-only files] in io/file.h) is reported as
// "torn" on stdout and is an error only with --finished.
// Exit: 0 fine, 1 a malformed line or document, 2 usage.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "io/error.h"
#include "io/zstd.h"

int main(int argc, char** argv) {
  bool finished = false;
  int bad = 0, files = 0;
  long long lines = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--finished") {
      finished = true;
      continue;
    }
    if (!arg.empty() && arg[0] == '-') {
      std::cerr << "usage: jsonl_check [--finished] FILE...\n";
      return 2;
    }
    const std::filesystem::path p(arg);
    if (!std::filesystem::exists(p)) continue;
    const bool compressed = arg.size() > 10 && arg.compare(arg.size() - 10, 10, ".jsonl.zst") == 0;
    std::string text;
    if (compressed) {
      try {
        io::ZstdFileReader reader(p);
        while (reader.read(text)) {
        }
        if (reader.torn()) {
          std::cout << arg << ": torn: bytes after the last complete zstd frame (at byte " << reader.complete_bytes()
                    << ")\n";
          if (finished) ++bad;
        }
      } catch (const std::exception& e) {
        std::cout << arg << ": not a valid framed log: " << e.what() << "\n";
        ++bad;
        continue;
      }
    } else {
      std::ifstream in(p, std::ios::binary);
      std::ostringstream ss;
      ss << in.rdbuf();
      text = ss.str();
    }
    ++files;
    if (!compressed && p.extension() != ".jsonl") {
      const auto j = nlohmann::json::parse(text, nullptr, false);
      if (j.is_discarded()) {
        std::cout << arg << ": not one valid JSON document (" << text.size() << " bytes)\n";
        ++bad;
      }
      continue;
    }
    std::size_t begin = 0;
    long long line = 0;
    while (begin < text.size()) {
      const std::size_t end = text.find('\n', begin);
      ++line;
      if (end == std::string::npos) {
        std::cout << arg << ":" << line << ": torn: unterminated last line (" << text.size() - begin << " bytes)\n";
        if (finished) ++bad;
        break;
      }
      const auto j = nlohmann::json::parse(text.begin() + static_cast<std::ptrdiff_t>(begin),
                                           text.begin() + static_cast<std::ptrdiff_t>(end), nullptr, false);
      if (!j.is_object()) {
        std::cout << arg << ":" << line
                  << ": not a JSON object: " << text.substr(begin, std::min<std::size_t>(80, end - begin)) << "\n";
        ++bad;
      }
      ++lines;
      begin = end + 1;
    }
  }
  if (bad > 0) return 1;
  std::cout << "jsonl_check: " << files << " files, " << lines << " lines, all complete\n";
  return 0;
}
