#include "support/reference_data.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace msp_test {

std::filesystem::path reference_dir() {
  const std::filesystem::path dir = std::filesystem::path(MSP_SOURCE_DIR) / "test" / "data" / "reference";
  if (!std::filesystem::is_directory(dir)) {
    throw std::runtime_error("reference_dir: " + dir.string() + " is not a directory");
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
