#pragma once
/// io::Error: a file system operation or a child process failed. The message
/// names the path (or the program) and the system's reason.

#include "io/cxx20.h"  // first: a consumer built as C++17 stops there

#include <stdexcept>
#include <string>

namespace io {

/// Root of the io layer's errors. The command line maps it to exit code 4
/// ("an output could not be written") where it came from writing, as every
/// writer of this layer does.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// strerror(err), thread-safe.
std::string errno_text(int err);

/// `s` in single quotes, as messages quote paths.
inline std::string quoted(const std::string& s) { return "'" + s + "'"; }

}  // namespace io
