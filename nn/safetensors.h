#pragma once
/// nn::safetensors: reading and writing the safetensors format (Hugging
/// Face's, the one `safetensors.torch.load_file` reads), for F32 and F64
/// tensors, plus `nn::save_weights` / `nn::load_weights` for modules.
///
/// Layout (pinned in docs/checkpoints.md):
///   bytes [0, 8)        N, the header length, u64 little-endian
///   bytes [8, 8+N)      a JSON object, padded with spaces so that N % 8 == 0:
///                       {"__metadata__": {str: str}, "<name>": {"dtype": "F32",
///                        "shape": [r, c], "data_offsets": [begin, end]}, ...}
///   bytes [8+N, end)    the data buffer: each tensor row-major, little-endian,
///                       at [begin, end) relative to the buffer start
///
/// Note [bias rank]
/// Our parameters are all 2-D, a bias being a [1 x n] row, but PyTorch's
/// state_dict holds Linear and LSTM biases as 1-D [n]. So that
/// `model.load_state_dict(load_file(f))` works in PyTorch, module weights are
/// written with one rule: a parameter whose last path component is `bias` or
/// starts with `bias_` (`bias_ih`, `bias_hh`, `bias_ih_l0`) and that has one
/// row is written 1-D [n]; everything else is written 2-D [rows, cols]. The
/// inverse on load needs no names: a 1-D [n] tensor is read as a [1 x n] row,
/// a 0-D scalar as [1 x 1].

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn {

/// A safetensors file that cannot be read or written: the message names the
/// file, the tensor and, where relevant, the byte offset in the file.
class SafetensorsError : public Error {
 public:
  using Error::Error;
};

namespace safetensors {

/// Element types we read and write. The other safetensors dtypes (F16, BF16,
/// I64, ...) are recognised on load and rejected with a clear message.
enum class Dtype { F32, F64 };

/// "F32" or "F64", as written in the header.
std::string_view dtype_name(Dtype dtype);

/// The largest header accepted on load, as in safetensors' own reader.
inline constexpr std::uint64_t kMaxHeaderBytes = 100'000'000;

/// One tensor as a file holds it: an F32 or F64 row-major matrix and the rank
/// it has in the file (see Note [bias rank]).
class Tensor {
 public:
  /// An empty [0 x 0] F32 matrix of rank 2.
  Tensor() = default;

  /// A [rows x cols] matrix, written with the 2-D shape [rows, cols].
  template <typename T>
  static Tensor matrix(autograd::Matrix<T> value);
  /// A [1 x n] row, written with the 1-D shape [n]. SafetensorsError if
  /// `row` does not have exactly one row.
  template <typename T>
  static Tensor vector(autograd::Matrix<T> row);
  /// A [1 x 1] value, written with the 0-D shape [].
  template <typename T>
  static Tensor scalar(T value);

  Dtype dtype() const;
  /// 0, 1 or 2: the number of entries of the shape in the file.
  int rank() const { return rank_; }
  /// The shape as written in the file: [], [cols] or [rows, cols].
  std::vector<std::uint64_t> shape() const;
  /// The shape as a matrix (rank 1 is [1 x n], rank 0 is [1 x 1]).
  Eigen::Index rows() const;
  Eigen::Index cols() const;
  /// Bytes the data takes in the file.
  std::uint64_t byte_size() const;

  /// The value, without conversion; SafetensorsError if the dtype is not T's.
  template <typename T>
  const autograd::Matrix<T>& value() const;
  /// The value converted to T (static_cast per element: F32 -> double is
  /// exact, F64 -> float rounds to nearest).
  template <typename T>
  autograd::Matrix<T> cast() const;

 private:
  std::variant<autograd::Matrix<float>, autograd::Matrix<double>> value_;
  int rank_ = 2;
};

/// Named tensors, in file order.
using NamedTensors = std::vector<std::pair<std::string, Tensor>>;
/// `__metadata__`: string keys to string values, in file order.
using Metadata = std::vector<std::pair<std::string, std::string>>;

/// A parsed file.
struct File {
  NamedTensors tensors;  ///< in data-buffer order
  Metadata metadata;     ///< empty if the file has no `__metadata__`
};

/// The bytes of a safetensors file: the header lists `__metadata__` first
/// (omitted when empty) and the tensors in the given order, compact JSON,
/// padded with spaces to a multiple of 8; the data follows in the same order.
/// SafetensorsError for an empty, duplicate or reserved (`__metadata__`)
/// name, a duplicate metadata key, or a string that is not valid UTF-8.
std::vector<unsigned char> serialize(const NamedTensors& tensors, const Metadata& metadata = {});

/// Parses and strictly validates a whole file held in memory. `source` (a
/// path, or e.g. "<memory>") starts every error message. Any byte input gives
/// either a File or a SafetensorsError: header length within the input and
/// at most kMaxHeaderBytes, a JSON object starting with '{', no duplicate
/// names or fields, known dtype (F32 or F64), rank <= 2, shape product times
/// element size equal to the offsets' span without overflow, tensors tiling
/// the buffer exactly (no gap, no overlap, no trailing bytes).
File parse(std::span<const unsigned char> bytes, const std::string& source);

/// serialize() then write_file_atomically().
void save(const std::string& path, const NamedTensors& tensors, const Metadata& metadata = {});
/// read_file() then parse().
File load(const std::string& path);

/// The whole content of a regular file; SafetensorsError naming the path if
/// it cannot be opened, is not a regular file, or changes size while read.
std::vector<unsigned char> read_file(const std::string& path);

/// Replaces `path` with `bytes` atomically: writes a temporary file
/// `.<name>.tmp.<pid>.<n>` in the same directory, fsyncs it, renames it over
/// `path`, then fsyncs the directory. A reader sees either the old content or
/// the new, never a mix; after a failure the old file is untouched and the
/// temporary file is removed. SafetensorsError with the path and errno text.
void write_file_atomically(const std::string& path, std::span<const unsigned char> bytes);

/// Whether a parameter path is a bias by Note [bias rank]: its last
/// component is `bias` or starts with `bias_`.
bool is_bias_name(std::string_view path);

/// The module's state_dict() (named parameters and buffers) as tensors of T's
/// dtype, with biases 1-D by Note [bias rank].
template <typename T>
NamedTensors module_tensors(const BasicModule<T>& module);

/// Copies `tensors` into the module's parameters and buffers. Names must
/// match state_dict() exactly; a 2-D tensor must have the parameter's shape,
/// a 1-D [n] fits a [1 x n] parameter and a 0-D one a [1 x 1]. With
/// `allow_cast` the dtype may differ (converted as Tensor::cast), otherwise
/// it must be T's. Everything is checked before any parameter changes, so on
/// error the module is untouched. SafetensorsError listing every missing and
/// unexpected name, or naming the first tensor with a wrong shape or dtype;
/// messages start with `context`.
template <typename T>
void assign_parameters(BasicModule<T>& module, const NamedTensors& tensors, bool allow_cast,
                       const std::string& context);

}  // namespace safetensors

/// Writes the module's parameters to a safetensors file (atomically) that
/// PyTorch's `model.load_state_dict(safetensors.torch.load_file(path))` reads
/// for a model of the same architecture: names are the dotted paths, dtype is
/// T's, biases are 1-D (Note [bias rank]). `metadata` goes to `__metadata__`.
template <typename T>
void save_weights(const BasicModule<T>& module, const std::string& path, const safetensors::Metadata& metadata = {});

/// Loads a safetensors file (ours, or PyTorch's `save_file(model.state_dict(),
/// path)`) into the module's parameters. Names must match exactly; shapes as
/// in assign_parameters. Like PyTorch's load_state_dict, an F32 file loads
/// into a double module (exactly) and an F64 file into a float module
/// (rounded to nearest). On any error (SafetensorsError naming the file and
/// tensor) the module is unchanged.
template <typename T>
void load_weights(BasicModule<T>& module, const std::string& path);

}  // namespace nn
