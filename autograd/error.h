#pragma once
/// The autograd exception hierarchy, rooted at autograd::Error.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <stdexcept>
#include <string>

namespace autograd {

/// Root of every error the autograd layer throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Operand shapes that an op cannot combine; the message names the op and
/// both shapes, e.g. `matmul: a is [3 x 5] but b is [4 x 2]`.
class ShapeError : public Error {
 public:
  using Error::Error;
};

/// Misuse of the graph: backward through a released graph, backward from a
/// tensor that does not require grad, an undefined tensor.
class GraphError : public Error {
 public:
  using Error::Error;
};

/// An argument outside its domain (index out of range, bad exponent...).
class ValueError : public Error {
 public:
  using Error::Error;
};

/// A failure reported by a numerical backend (e.g. a singular matrix).
class NumericalError : public Error {
 public:
  using Error::Error;
};

/// "[r x c]", the shape notation of every message.
// Built by appending: `"[" + std::to_string(r)` (const char* + string&&,
// which inserts at position 0) trips a known false -Wrestrict of g++ 12
// at -O3, which -Werror turns into a failed Release build.
inline std::string shape_str(long rows, long cols) {
  std::string s = "[";
  s += std::to_string(rows);
  s += " x ";
  s += std::to_string(cols);
  s += ']';
  return s;
}

}  // namespace autograd
