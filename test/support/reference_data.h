#pragma once
/// Helpers for tests that read the golden reference data committed in
/// test/data/reference/ (provenance and checksums in its README.md).

#include <filesystem>
#include <string>

namespace msp_test {

/// The repository's test/data/reference/ folder, found from MSP_SOURCE_DIR
/// (the source tree the tests were configured from). Throws
/// std::runtime_error if it does not exist.
std::filesystem::path reference_dir();

/// Reads a whole file into a string; throws std::runtime_error naming the file.
std::string read_file(const std::filesystem::path& path);

}  // namespace msp_test
