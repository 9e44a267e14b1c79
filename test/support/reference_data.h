#pragma once
/// Helpers for tests that read the golden reference data in ../shared.

#include <filesystem>
#include <string>

namespace msp_test {

/// The shared/ folder: $MSP_SHARED if set, else the path configured at build
/// time (../shared beside the repository root). Throws if it does not exist.
std::filesystem::path shared_dir();

/// Reads a whole file into a string; throws std::runtime_error naming the file.
std::string read_file(const std::filesystem::path& path);

}  // namespace msp_test
