#pragma once
/// The byte form of the checkpoint sections that selfplay's components save
/// themselves (Note [component state], trainer.cpp): little-endian values
/// and length-prefixed arrays, written by ByteWriter and read back by
/// ByteReader, which refuses a truncated or garbled section with an Error
/// that names it. Also the sections of the random streams, which are library
/// types: the two generators' save_rng_state / load_rng_state.
///
///   ByteWriter w;
///   w.put<std::int64_t>(seen);
///   w.put_span(values.data(), values.size());
///   ck.set_blob("reservoir", w.take());
///
///   ByteReader r(ck.blob("reservoir"), "reservoir");
///   const auto seen = r.get<std::int64_t>();
///   r.get_vector(values);
///   r.finish();  // no trailing bytes

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "envs/random.h"
#include "selfplay/config.h"

namespace selfplay {

/// Builds one section's bytes.
class ByteWriter {
 public:
  /// Appends the bytes of `v` (a trivially copyable value, host order: the
  /// project's machines are little-endian).
  template <class V>
  void put(V v) {
    static_assert(std::is_trivially_copyable_v<V>);
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes_.append(p, sizeof(V));
  }
  /// Appends `n` as a std::uint64_t, then the n values at `data`.
  template <class V>
  void put_span(const V* data, std::size_t n) {
    static_assert(std::is_trivially_copyable_v<V>);
    put<std::uint64_t>(n);
    if (n > 0) bytes_.append(reinterpret_cast<const char*>(data), n * sizeof(V));
  }
  /// The bytes written so far; the writer is left empty.
  std::string take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

/// Reads one section back, bounds-checked. Every error is an Error
/// "checkpoint: section <what> is malformed: <why>". Holds a reference to
/// `bytes`, which must outlive it.
class ByteReader {
 public:
  ByteReader(const std::string& bytes, std::string what) : bytes_(bytes), what_(std::move(what)) {}
  /// The next value; "truncated" if fewer than sizeof(V) bytes are left.
  template <class V>
  V get() {
    static_assert(std::is_trivially_copyable_v<V>);
    need(sizeof(V));
    V v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(V));
    pos_ += sizeof(V);
    return v;
  }
  /// A length-prefixed array written by put_span, into `out` (resized).
  template <class V>
  void get_vector(std::vector<V>& out) {
    const std::uint64_t n = get<std::uint64_t>();
    if (n > (bytes_.size() - pos_) / sizeof(V)) fail("a length runs past the end");
    out.resize(static_cast<std::size_t>(n));
    // An empty vector's data() may be null, and memcpy(nullptr, p, 0) is
    // undefined behaviour (found by UBSan on resume: empty index vectors).
    if (n > 0) std::memcpy(out.data(), bytes_.data() + pos_, static_cast<std::size_t>(n) * sizeof(V));
    pos_ += static_cast<std::size_t>(n) * sizeof(V);
  }
  /// "unexpected trailing bytes" unless every byte was read.
  void finish() const {
    if (pos_ != bytes_.size()) fail("unexpected trailing bytes");
  }
  /// Throws the section's Error with `why`.
  [[noreturn]] void fail(const std::string& why) const {
    throw Error("checkpoint: section " + what_ + " is malformed: " + why);
  }

 private:
  void need(std::size_t n) const {
    if (bytes_.size() - pos_ < n) fail("truncated");
  }
  const std::string& bytes_;
  std::string what_;
  std::size_t pos_ = 0;
};

/// A std::mt19937_64's state as the standard's text form (operator<<).
std::string save_rng_state(const std::mt19937_64& rng);
/// Restores save_rng_state's text; Error "checkpoint: the <what> random
/// state is malformed" if it does not read as a state.
void load_rng_state(std::mt19937_64& rng, const std::string& text, const std::string& what);

/// An envs::Rng's state: its kStateWords words (length-prefixed), then the
/// position.
std::string save_rng_state(const envs::Rng& rng);
/// Restores save_rng_state's bytes; a ByteReader Error naming section
/// `what` for a truncated or garbled one (a word count other than
/// kStateWords, a position past it, trailing bytes).
void load_rng_state(envs::Rng& rng, const std::string& bytes, const std::string& what);

}  // namespace selfplay
