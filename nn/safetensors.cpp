#include "nn/safetensors.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "io/file.h"

namespace nn::safetensors {
namespace {

using autograd::Matrix;

template <typename T>
constexpr Dtype dtype_of() {
  static_assert(std::is_same_v<T, float> || std::is_same_v<T, double>, "safetensors: T must be float or double");
  return std::is_same_v<T, float> ? Dtype::F32 : Dtype::F64;
}

std::uint64_t dtype_size(Dtype dtype) { return dtype == Dtype::F32 ? 4 : 8; }

std::string shape_text(const std::vector<std::uint64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

std::string in_quotes(const std::string& s) { return "'" + s + "'"; }

// --- little-endian element coding -------------------------------------------

template <typename T>
using Bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;

template <typename T>
void append_le(std::vector<unsigned char>& out, const Matrix<T>& m) {
  const T* data = m.data();
  const auto n = static_cast<std::size_t>(m.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto bits = std::bit_cast<Bits<T>>(data[i]);
    for (std::size_t b = 0; b < sizeof(T); ++b) out.push_back(static_cast<unsigned char>(bits >> (8 * b)));
  }
}

template <typename T>
Matrix<T> decode_le(const unsigned char* p, Eigen::Index rows, Eigen::Index cols) {
  Matrix<T> m(rows, cols);
  T* data = m.data();
  const auto n = static_cast<std::size_t>(m.size());
  for (std::size_t i = 0; i < n; ++i, p += sizeof(T)) {
    Bits<T> bits = 0;
    for (std::size_t b = 0; b < sizeof(T); ++b) bits |= static_cast<Bits<T>>(p[b]) << (8 * b);
    data[i] = std::bit_cast<T>(bits);
  }
  return m;
}

// --- header JSON ---------------------------------------------------------------

// The dtypes of the safetensors specification that we do not read, so that
// a file holding one gets "not supported" rather than "unknown".
bool is_other_spec_dtype(const std::string& d) {
  static const std::set<std::string> names = {"BOOL",    "U8",      "I8",  "I16",     "U16",     "F16",
                                              "BF16",    "I32",     "U32", "I64",     "U64",     "F8_E5M2",
                                              "F8_E4M3", "F8_E8M0", "F4",  "F6_E2M3", "F6_E3M2", "C64"};
  return names.count(d) != 0;
}

// One header entry as parsed, before validation.
struct Entry {
  std::string name;
  std::string dtype;
  std::vector<std::uint64_t> shape;
  std::vector<std::uint64_t> offsets;
  bool has_dtype = false, has_shape = false, has_offsets = false;
};

// Note [SAX header parser]
// The header is parsed with nlohmann's SAX interface rather than into a DOM:
// the parser is iterative (no recursion on deeply nested input), our handler
// accepts only the three levels the format has, so nesting never grows, and
// it sees every key, so duplicate names and fields — which a DOM silently
// collapses — are rejected. Every event not allowed in the current state
// throws; nlohmann's own syntax errors arrive through parse_error().
class HeaderParser final : public nlohmann::json_sax<nlohmann::json> {
 public:
  explicit HeaderParser(std::string prefix) : prefix_(std::move(prefix)) {}

  std::vector<Entry> entries;
  Metadata metadata;
  bool has_metadata = false;

  bool null() override { return unexpected("null"); }
  bool boolean(bool) override { return unexpected("a boolean"); }
  bool number_integer(number_integer_t) override {
    if (state_ == State::Shape || state_ == State::Offsets) {
      fail(where() + " must hold non-negative integers, found a negative number");
    }
    return unexpected("a number");
  }
  bool number_unsigned(number_unsigned_t v) override {
    if (state_ == State::Shape) {
      if (current().shape.size() == 2) {
        fail(where() + " has more than 2 entries; only tensors of rank 0, 1 and 2 are supported");
      }
      current().shape.push_back(v);
      return true;
    }
    if (state_ == State::Offsets) {
      if (current().offsets.size() == 2) fail(where() + " must have exactly 2 entries [begin, end]");
      current().offsets.push_back(v);
      return true;
    }
    return unexpected("a number");
  }
  bool number_float(number_float_t, const string_t& text) override {
    if (state_ == State::Shape || state_ == State::Offsets) {
      fail(where() + " must hold non-negative integers below 2^64, found " + text);
    }
    return unexpected("a number");
  }
  bool string(string_t& s) override {
    if (state_ == State::MetaValue) {
      metadata.emplace_back(std::move(meta_key_), std::move(s));
      state_ = State::MetaKey;
      return true;
    }
    if (state_ == State::EntryValue && field_ == "dtype") {
      current().dtype = std::move(s);
      state_ = State::EntryKey;
      return true;
    }
    return unexpected("a string");
  }
  bool binary(binary_t&) override { return unexpected("binary data"); }
  bool start_object(std::size_t) override {
    if (state_ == State::Start) {
      state_ = State::RootKey;
      return true;
    }
    if (state_ == State::RootValue) {
      if (root_key_ == "__metadata__") {
        has_metadata = true;
        state_ = State::MetaKey;
      } else {
        entries.push_back(Entry{});
        entries.back().name = root_key_;
        state_ = State::EntryKey;
      }
      return true;
    }
    return unexpected("an object");
  }
  bool key(string_t& k) override {
    if (state_ == State::RootKey) {
      if (!root_keys_.insert(k).second) {
        fail(k == "__metadata__" ? std::string("__metadata__ appears twice") : "duplicate tensor name " + in_quotes(k));
      }
      root_key_ = k;
      state_ = State::RootValue;
      return true;
    }
    if (state_ == State::MetaKey) {
      if (!meta_keys_.insert(k).second) fail("duplicate __metadata__ key " + in_quotes(k));
      meta_key_ = k;
      state_ = State::MetaValue;
      return true;
    }
    if (state_ == State::EntryKey) {
      Entry& e = current();
      bool* seen = k == "dtype"          ? &e.has_dtype
                   : k == "shape"        ? &e.has_shape
                   : k == "data_offsets" ? &e.has_offsets
                                         : nullptr;
      if (seen == nullptr) {
        fail("tensor " + in_quotes(e.name) + ": unknown field " + in_quotes(k) +
             " (expected dtype, shape and data_offsets)");
      }
      if (*seen) fail("tensor " + in_quotes(e.name) + ": duplicate field " + in_quotes(k));
      *seen = true;
      field_ = k;
      state_ = State::EntryValue;
      return true;
    }
    return unexpected("a key");
  }
  bool end_object() override {
    if (state_ == State::RootKey) {
      state_ = State::Done;
      return true;
    }
    if (state_ == State::MetaKey) {
      state_ = State::RootKey;
      return true;
    }
    if (state_ == State::EntryKey) {
      const Entry& e = current();
      for (const auto& [has, field] : {std::pair{e.has_dtype, "dtype"}, std::pair{e.has_shape, "shape"},
                                       std::pair{e.has_offsets, "data_offsets"}}) {
        if (!has) fail("tensor " + in_quotes(e.name) + ": missing field '" + field + "'");
      }
      state_ = State::RootKey;
      return true;
    }
    return unexpected("the end of an object");
  }
  bool start_array(std::size_t) override {
    if (state_ == State::EntryValue && field_ == "shape") {
      state_ = State::Shape;
      return true;
    }
    if (state_ == State::EntryValue && field_ == "data_offsets") {
      state_ = State::Offsets;
      return true;
    }
    return unexpected("an array");
  }
  bool end_array() override {
    if (state_ == State::Shape) {
      state_ = State::EntryKey;
      return true;
    }
    if (state_ == State::Offsets) {
      if (current().offsets.size() != 2) fail(where() + " must have exactly 2 entries [begin, end]");
      state_ = State::EntryKey;
      return true;
    }
    return unexpected("the end of an array");
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& ex) override {
    // ex.what() carries nlohmann's position within the header text.
    fail(std::string("header is not valid JSON (positions count from the header start, file byte 8): ") + ex.what());
  }

 private:
  enum class State { Start, RootKey, RootValue, MetaKey, MetaValue, EntryKey, EntryValue, Shape, Offsets, Done };

  [[noreturn]] void fail(const std::string& what) const { throw SafetensorsError(prefix_ + what); }

  Entry& current() { return entries.back(); }

  std::string where() const {
    switch (state_) {
      case State::Start:
        return "the header";
      case State::RootKey:
        return "the header object";
      case State::RootValue:
        return root_key_ == "__metadata__" ? std::string("__metadata__") : "tensor " + in_quotes(root_key_);
      case State::MetaKey:
        return "__metadata__";
      case State::MetaValue:
        return "__metadata__ key " + in_quotes(meta_key_);
      case State::EntryKey:
      case State::EntryValue:
      case State::Shape:
      case State::Offsets:
        return "tensor " + in_quotes(entries.back().name) + " field " + in_quotes(field_);
      case State::Done:
        break;
    }
    return "the header";
  }

  bool unexpected(const std::string& found) const {
    std::string expected;
    switch (state_) {
      case State::Start:
        expected = "an object";
        break;
      case State::RootKey:
        expected = "a tensor name";
        break;
      case State::RootValue:
        expected = "an object";
        break;
      case State::MetaKey:
        expected = "a key";
        break;
      case State::MetaValue:
        expected = "a string value";
        break;
      case State::EntryKey:
        expected = "a field name";
        break;
      case State::EntryValue:
        expected = field_ == "dtype" ? "a string" : "an array of non-negative integers";
        break;
      case State::Shape:
      case State::Offsets:
        expected = "a non-negative integer";
        break;
      case State::Done:
        expected = "nothing";
        break;
    }
    fail(where() + ": expected " + expected + ", found " + found);
  }

  std::string prefix_;
  State state_ = State::Start;
  std::set<std::string> root_keys_, meta_keys_;
  std::string root_key_, meta_key_, field_;
};

std::uint64_t read_u64_le(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int b = 0; b < 8; ++b) v |= static_cast<std::uint64_t>(p[b]) << (8 * b);
  return v;
}

std::string errno_text(int err) { return std::strerror(err); }

// Closes a file descriptor on scope exit unless released.
using io::Fd;  // the ground floor's (io/file.h)

}  // namespace

// --- Tensor ------------------------------------------------------------------

std::string_view dtype_name(Dtype dtype) { return dtype == Dtype::F32 ? "F32" : "F64"; }

template <typename T>
Tensor Tensor::matrix(autograd::Matrix<T> value) {
  static_assert(dtype_of<T>() == Dtype::F32 || dtype_of<T>() == Dtype::F64);
  Tensor t;
  t.value_ = std::move(value);
  t.rank_ = 2;
  return t;
}

template <typename T>
Tensor Tensor::vector(autograd::Matrix<T> row) {
  if (row.rows() != 1) {
    throw SafetensorsError("safetensors: Tensor::vector needs a [1 x n] row, got " +
                           autograd::shape_str(row.rows(), row.cols()));
  }
  Tensor t = matrix<T>(std::move(row));
  t.rank_ = 1;
  return t;
}

template <typename T>
Tensor Tensor::scalar(T value) {
  autograd::Matrix<T> m(1, 1);
  m(0, 0) = value;
  Tensor t = matrix<T>(std::move(m));
  t.rank_ = 0;
  return t;
}

Dtype Tensor::dtype() const { return value_.index() == 0 ? Dtype::F32 : Dtype::F64; }

Eigen::Index Tensor::rows() const {
  return std::visit([](const auto& m) { return m.rows(); }, value_);
}

Eigen::Index Tensor::cols() const {
  return std::visit([](const auto& m) { return m.cols(); }, value_);
}

std::vector<std::uint64_t> Tensor::shape() const {
  const auto r = static_cast<std::uint64_t>(rows());
  const auto c = static_cast<std::uint64_t>(cols());
  if (rank_ == 0) return {};
  if (rank_ == 1) return {c};
  return {r, c};
}

std::uint64_t Tensor::byte_size() const {
  return static_cast<std::uint64_t>(rows()) * static_cast<std::uint64_t>(cols()) * dtype_size(dtype());
}

template <typename T>
const autograd::Matrix<T>& Tensor::value() const {
  const auto* m = std::get_if<autograd::Matrix<T>>(&value_);
  if (m == nullptr) {
    throw SafetensorsError("safetensors: tensor is " + std::string(dtype_name(dtype())) + ", not " +
                           std::string(dtype_name(dtype_of<T>())));
  }
  return *m;
}

template <typename T>
autograd::Matrix<T> Tensor::cast() const {
  return std::visit([](const auto& m) -> autograd::Matrix<T> { return m.template cast<T>(); }, value_);
}

// --- serialize / parse ---------------------------------------------------------

namespace {

// serialize(), with `prefix` starting every error message.
std::vector<unsigned char> serialize_with(const NamedTensors& tensors, const Metadata& metadata,
                                          const std::string& prefix) {
  auto check_utf8 = [&](const std::string& s, const std::string& what) {
    try {
      (void)nlohmann::json(s).dump();
    } catch (const nlohmann::json::exception&) {
      throw SafetensorsError(prefix + what + " is not valid UTF-8");
    }
  };
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata.empty()) {
    nlohmann::ordered_json meta = nlohmann::ordered_json::object();
    std::set<std::string> keys;
    for (const auto& [k, v] : metadata) {
      check_utf8(k, "__metadata__ key " + in_quotes(k));
      check_utf8(v, "the value of __metadata__ key " + in_quotes(k));
      if (!keys.insert(k).second) throw SafetensorsError(prefix + "duplicate __metadata__ key " + in_quotes(k));
      meta[k] = v;
    }
    header["__metadata__"] = std::move(meta);
  }
  std::set<std::string> names;
  std::uint64_t offset = 0;
  for (const auto& [name, t] : tensors) {
    if (name.empty()) throw SafetensorsError(prefix + "a tensor name must not be empty");
    if (name == "__metadata__") throw SafetensorsError(prefix + "'__metadata__' is reserved, not a tensor name");
    check_utf8(name, "tensor name " + in_quotes(name));
    if (!names.insert(name).second) throw SafetensorsError(prefix + "duplicate tensor name " + in_quotes(name));
    const std::uint64_t end = offset + t.byte_size();
    header[name] = {{"dtype", dtype_name(t.dtype())}, {"shape", t.shape()}, {"data_offsets", {offset, end}}};
    offset = end;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');  // pad as safetensors does: N % 8 == 0

  std::vector<unsigned char> out;
  out.reserve(8 + text.size() + offset);
  const auto n = static_cast<std::uint64_t>(text.size());
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<unsigned char>(n >> (8 * b)));
  out.insert(out.end(), text.begin(), text.end());
  for (const auto& [name, t] : tensors) {
    if (t.dtype() == Dtype::F32) {
      append_le(out, t.value<float>());
    } else {
      append_le(out, t.value<double>());
    }
  }
  return out;
}

template <typename T>
Tensor make_tensor(Matrix<T> m, std::size_t rank) {
  if (rank == 2) return Tensor::matrix<T>(std::move(m));
  if (rank == 1) return Tensor::vector<T>(std::move(m));
  return Tensor::scalar<T>(m(0, 0));
}

}  // namespace

std::vector<unsigned char> serialize(const NamedTensors& tensors, const Metadata& metadata) {
  return serialize_with(tensors, metadata, "safetensors: ");
}

namespace {

// parse()'s steps. Each error message starts with `prefix`
// ("safetensors: '<source>': ").

// The 8-byte header length, checked against the limit and the file size.
std::uint64_t checked_header_length(std::span<const unsigned char> bytes, const std::string& prefix) {
  const std::uint64_t size = bytes.size();
  if (size < 8) {
    throw SafetensorsError(prefix + "file is " + std::to_string(size) +
                           " bytes, shorter than the 8-byte header length (truncated?)");
  }
  const std::uint64_t n = read_u64_le(bytes.data());
  if (n > kMaxHeaderBytes) {
    throw SafetensorsError(prefix + "header length " + std::to_string(n) + " (file bytes 0..8) exceeds the limit of " +
                           std::to_string(kMaxHeaderBytes) + " bytes");
  }
  if (n > size - 8) {
    throw SafetensorsError(prefix + "header length " + std::to_string(n) + " (file bytes 0..8) exceeds the " +
                           std::to_string(size - 8) + " bytes after the length field (truncated?)");
  }
  if (n == 0 || bytes[8] != '{') throw SafetensorsError(prefix + "header (file byte 8) does not start with '{'");
  return n;
}

// One header entry placed in the data buffer.
struct PlacedEntry {
  const Entry* entry;
  Dtype dtype;
  std::uint64_t begin, end;
};

// The sizes of the file's parts, for the checks and their messages.
struct FileLayout {
  std::uint64_t size;         // the whole file
  std::uint64_t data_start;   // 8 + header length
  std::uint64_t buffer_size;  // size - data_start
};

Dtype entry_dtype(const Entry& e, const std::string& what) {
  if (e.dtype == "F32") return Dtype::F32;
  if (e.dtype == "F64") return Dtype::F64;
  if (is_other_spec_dtype(e.dtype)) {
    throw SafetensorsError(what + "dtype " + in_quotes(e.dtype) + " is not supported (only F32 and F64)");
  }
  throw SafetensorsError(what + "unknown dtype " + in_quotes(e.dtype));
}

// The bytes the entry's shape of `dtype` needs, refusing overflow.
std::uint64_t entry_nbytes(const Entry& e, Dtype dtype, const std::string& what) {
  std::uint64_t elements = 1;
  for (const std::uint64_t d : e.shape) {
    if (d > static_cast<std::uint64_t>(std::numeric_limits<Eigen::Index>::max())) {
      throw SafetensorsError(what + "shape " + shape_text(e.shape) + " has a dimension too large to index");
    }
    if (__builtin_mul_overflow(elements, d, &elements)) {
      throw SafetensorsError(what + "shape " + shape_text(e.shape) + " has more elements than fit in 64 bits");
    }
  }
  std::uint64_t nbytes = 0;
  if (__builtin_mul_overflow(elements, dtype_size(dtype), &nbytes)) {
    throw SafetensorsError(what + "shape " + shape_text(e.shape) + " of " + e.dtype +
                           " needs more bytes than fit in 64 bits");
  }
  return nbytes;
}

// One entry validated on its own: dtype, shape and offsets inside the buffer.
PlacedEntry place_entry(const Entry& e, const FileLayout& at, const std::string& prefix) {
  const std::string what = prefix + "tensor " + in_quotes(e.name) + ": ";
  const Dtype dtype = entry_dtype(e, what);
  const std::uint64_t nbytes = entry_nbytes(e, dtype, what);
  const std::uint64_t begin = e.offsets[0], end = e.offsets[1];
  const std::string range = "data_offsets [" + std::to_string(begin) + ", " + std::to_string(end) + "]";
  if (end < begin) throw SafetensorsError(what + range + " end before begin");
  if (end > at.buffer_size) {
    // data_start + end cannot overflow here: end <= buffer_size <= size.
    throw SafetensorsError(what + range + " reach file byte " + std::to_string(at.data_start) + " + " +
                           std::to_string(end) + ", past the end of the " + std::to_string(at.buffer_size) +
                           "-byte data buffer (file size " + std::to_string(at.size) + "; truncated?)");
  }
  if (end - begin != nbytes) {
    throw SafetensorsError(what + range + " span " + std::to_string(end - begin) + " bytes, but shape " +
                           shape_text(e.shape) + " of " + e.dtype + " needs " + std::to_string(nbytes));
  }
  return {&e, dtype, begin, end};
}

// The tensors must tile the buffer: sorted by offsets, each begins where the
// previous ended, and the last ends at the end of the file. Returns them in
// buffer order.
std::vector<const PlacedEntry*> tile_buffer(const std::vector<PlacedEntry>& placed, const FileLayout& at,
                                            const std::string& prefix) {
  std::vector<const PlacedEntry*> order;
  order.reserve(placed.size());
  for (const PlacedEntry& p : placed) order.push_back(&p);
  // A total order (ties, which the checks below reject anyway, by header
  // position) so that std::sort gives what stable_sort would. Not stable_sort:
  // with clang + libstdc++ 12 ASan reports its temporary buffer as operator
  // new released by free (alloc-dealloc-mismatch), which stops the sanitizer run.
  std::sort(order.begin(), order.end(), [](const PlacedEntry* a, const PlacedEntry* b) {
    if (a->begin != b->begin) return a->begin < b->begin;
    if (a->end != b->end) return a->end < b->end;
    return a < b;
  });
  std::uint64_t covered = 0;
  for (const PlacedEntry* p : order) {
    if (p->begin != covered) {
      throw SafetensorsError(
          prefix + "tensor " + in_quotes(p->entry->name) + ": data_offsets begin at buffer byte " +
          std::to_string(p->begin) + " (file byte " + std::to_string(at.data_start + p->begin) + ") but " +
          (p->begin > covered
               ? "the tensors before it end at buffer byte " + std::to_string(covered) + " (a gap)"
               : "the tensor before it extends to buffer byte " + std::to_string(covered) + " (overlap)"));
    }
    covered = p->end;
  }
  if (covered != at.buffer_size) {
    throw SafetensorsError(prefix + "the tensors cover " + std::to_string(covered) + " of the " +
                           std::to_string(at.buffer_size) + " data bytes; file bytes " +
                           std::to_string(at.data_start + covered) + ".." + std::to_string(at.size) +
                           " belong to no tensor");
  }
  return order;
}

Tensor decode_placed(const PlacedEntry& p, const unsigned char* data) {
  const auto& s = p.entry->shape;
  const auto rows = static_cast<Eigen::Index>(s.size() == 2 ? s[0] : 1);
  const auto cols = static_cast<Eigen::Index>(s.size() == 2 ? s[1] : s.size() == 1 ? s[0] : 1);
  return p.dtype == Dtype::F32 ? make_tensor(decode_le<float>(data, rows, cols), s.size())
                               : make_tensor(decode_le<double>(data, rows, cols), s.size());
}

}  // namespace

File parse(std::span<const unsigned char> bytes, const std::string& source) {
  const std::string prefix = "safetensors: " + in_quotes(source) + ": ";
  const std::uint64_t n = checked_header_length(bytes, prefix);
  const unsigned char* header = bytes.data() + 8;
  HeaderParser sax(prefix);
  try {
    nlohmann::json::sax_parse(header, header + n, &sax, nlohmann::json::input_format_t::json, /*strict=*/true);
  } catch (const nlohmann::json::exception& e) {  // parse errors arrive through parse_error(); this is a backstop
    throw SafetensorsError(prefix + "header is not valid JSON: " + e.what());
  }

  // Validate every entry on its own, in header order, then their tiling.
  const FileLayout layout{bytes.size(), 8 + n, bytes.size() - (8 + n)};
  std::vector<PlacedEntry> placed;
  placed.reserve(sax.entries.size());
  for (const Entry& e : sax.entries) placed.push_back(place_entry(e, layout, prefix));
  const std::vector<const PlacedEntry*> order = tile_buffer(placed, layout, prefix);

  File file;
  file.metadata = std::move(sax.metadata);
  file.tensors.reserve(order.size());
  for (const PlacedEntry* p : order) {
    file.tensors.emplace_back(p->entry->name, decode_placed(*p, bytes.data() + layout.data_start + p->begin));
  }
  return file;
}

// --- files -----------------------------------------------------------------------

std::vector<unsigned char> read_file(const std::string& path) {
  const std::string prefix = "safetensors: " + in_quotes(path) + ": ";
  Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) {
    const int err = errno;
    throw SafetensorsError(prefix + "cannot open: " + errno_text(err));
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) {
    const int err = errno;
    throw SafetensorsError(prefix + "cannot stat: " + errno_text(err));
  }
  if (!S_ISREG(st.st_mode)) throw SafetensorsError(prefix + "not a regular file");
  const auto size = static_cast<std::size_t>(st.st_size);
  std::vector<unsigned char> bytes(size);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t got = ::read(fd.get(), bytes.data() + done, size - done);
    if (got < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      throw SafetensorsError(prefix + "read failed: " + errno_text(err));
    }
    if (got == 0) {
      throw SafetensorsError(prefix + "file shrank while being read (" + std::to_string(done) + " of " +
                             std::to_string(size) + " bytes)");
    }
    done += static_cast<std::size_t>(got);
  }
  unsigned char extra = 0;
  ssize_t more = 0;
  do {
    more = ::read(fd.get(), &extra, 1);
  } while (more < 0 && errno == EINTR);
  if (more != 0) throw SafetensorsError(prefix + "file grew while being read");
  return bytes;
}

void write_file_atomically(const std::string& path, std::span<const unsigned char> bytes) {
  // The one atomic writer (Note [atomic writes], io/file.h), its errors as nn's.
  try {
    io::write_file_atomically(path, bytes);
  } catch (const io::Error& e) {
    throw SafetensorsError(std::string("safetensors: ") + e.what());
  }
}

void save(const std::string& path, const NamedTensors& tensors, const Metadata& metadata) {
  write_file_atomically(path, serialize_with(tensors, metadata, "safetensors: " + in_quotes(path) + ": "));
}

File load(const std::string& path) { return parse(read_file(path), path); }

// --- modules -------------------------------------------------------------------

bool is_bias_name(std::string_view path) {
  const auto dot = path.rfind('.');
  const std::string_view last = dot == std::string_view::npos ? path : path.substr(dot + 1);
  return last == "bias" || last.starts_with("bias_");
}

template <typename T>
NamedTensors module_tensors(const BasicModule<T>& module) {
  NamedTensors out;
  // The state_dict: parameters and buffers (the same as named_parameters()
  // for a module without buffers, so such files are unchanged).
  for (const auto& [name, p] : module.state_dict()) {
    if (is_bias_name(name) && p.rows() == 1) {
      out.emplace_back(name, Tensor::vector<T>(p.value()));
    } else {
      out.emplace_back(name, Tensor::matrix<T>(p.value()));
    }
  }
  return out;
}

template <typename T>
void assign_parameters(BasicModule<T>& module, const NamedTensors& tensors, bool allow_cast,
                       const std::string& context) {
  auto fail = [&](const std::string& what) { return SafetensorsError(context + what); };
  std::map<std::string, const Tensor*> by_name;
  for (const auto& [name, t] : tensors) {
    if (!by_name.emplace(name, &t).second) throw fail("duplicate tensor " + in_quotes(name));
  }
  auto params = module.state_dict();  // parameters and buffers
  std::string missing, unexpected;
  std::set<std::string> param_names;
  for (const auto& [name, p] : params) {
    param_names.insert(name);
    if (by_name.count(name) == 0) missing += (missing.empty() ? "" : ", ") + name;
  }
  for (const auto& [name, t] : tensors) {
    if (param_names.count(name) == 0) unexpected += (unexpected.empty() ? "" : ", ") + name;
  }
  if (!missing.empty() || !unexpected.empty()) {
    std::string msg = "tensor names do not match the module's parameters";
    if (!missing.empty()) msg += "; missing: " + missing;
    if (!unexpected.empty()) msg += "; unexpected: " + unexpected;
    throw fail(msg);
  }
  for (const auto& [name, p] : params) {
    const Tensor& t = *by_name.at(name);
    const bool fits =
        t.rank() == 2 ? (t.rows() == p.rows() && t.cols() == p.cols()) : (p.rows() == 1 && t.cols() == p.cols());
    if (!fits) {
      throw fail("tensor " + in_quotes(name) + " has shape " + shape_text(t.shape()) + " but the parameter is " +
                 autograd::shape_str(p.rows(), p.cols()));
    }
    if (!allow_cast && t.dtype() != dtype_of<T>()) {
      throw fail("tensor " + in_quotes(name) + " is " + std::string(dtype_name(t.dtype())) + " but the module holds " +
                 std::string(dtype_name(dtype_of<T>())));
    }
  }
  for (auto& [name, p] : params) {
    const Tensor& t = *by_name.at(name);
    if (t.dtype() == dtype_of<T>()) {
      p.value() = t.value<T>();
    } else {
      p.value() = t.cast<T>();
    }
  }
}

#define MSP_SAFETENSORS_INSTANTIATE(T)                            \
  template Tensor Tensor::matrix<T>(autograd::Matrix<T>);         \
  template Tensor Tensor::vector<T>(autograd::Matrix<T>);         \
  template Tensor Tensor::scalar<T>(T);                           \
  template const autograd::Matrix<T>& Tensor::value<T>() const;   \
  template autograd::Matrix<T> Tensor::cast<T>() const;           \
  template NamedTensors module_tensors<T>(const BasicModule<T>&); \
  template void assign_parameters<T>(BasicModule<T>&, const NamedTensors&, bool, const std::string&);

MSP_SAFETENSORS_INSTANTIATE(float)
MSP_SAFETENSORS_INSTANTIATE(double)
#undef MSP_SAFETENSORS_INSTANTIATE

}  // namespace nn::safetensors

namespace nn {

template <typename T>
void save_weights(const BasicModule<T>& module, const std::string& path, const safetensors::Metadata& metadata) {
  safetensors::save(path, safetensors::module_tensors(module), metadata);
}

template <typename T>
void load_weights(BasicModule<T>& module, const std::string& path) {
  const safetensors::File file = safetensors::load(path);
  safetensors::assign_parameters(module, file.tensors, /*allow_cast=*/true, "load_weights: '" + path + "': ");
}

template void save_weights<float>(const BasicModule<float>&, const std::string&, const safetensors::Metadata&);
template void save_weights<double>(const BasicModule<double>&, const std::string&, const safetensors::Metadata&);
template void load_weights<float>(BasicModule<float>&, const std::string&);
template void load_weights<double>(BasicModule<double>&, const std::string&);

}  // namespace nn
