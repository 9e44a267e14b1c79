#include "support/shared_dir.h"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace msp_test {

std::filesystem::path shared_dir() {
  std::filesystem::path dir;
  if (const char* env = std::getenv("MSP_SHARED"); env != nullptr && *env != '\0') {
    dir = env;
  } else {
    dir = MSP_SHARED_DIR;
  }
  if (!std::filesystem::is_directory(dir)) {
    throw std::runtime_error("shared_dir: " + dir.string() +
                             " is not a directory; set MSP_SHARED to the shared/ folder");
  }
  return dir;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("read_file: cannot open " + path.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace msp_test
