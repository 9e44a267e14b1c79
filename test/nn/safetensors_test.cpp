// Tests of nn/safetensors.h: the byte layout (pinned by hand-built files),
// bit-exact round trips, strict validation of hostile input, atomic writes,
// and the module helpers save_weights / load_weights.

#include "nn/safetensors.h"

#include <signal.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nn_test_util.h"

namespace {

namespace st = nn::safetensors;
namespace fs = std::filesystem;
using nn_test::bit_equal;
using nn_test::Bytes;
using nn_test::contains;
using nn_test::expect_same_parameters;
using nn_test::random_matrix;
using nn_test::read_bytes;
using nn_test::TempDir;
using nn_test::write_bytes;

// A file from a header text (not padded) and data bytes, for hostile input.
// (Built as a string: GCC 12's -Warray-bounds misfires on vector::insert here.)
Bytes make_file(const std::string& header, const Bytes& data) {
  std::string out;
  const std::uint64_t n = header.size();
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<char>(n >> (8 * b)));
  out += header;
  out.append(data.begin(), data.end());
  return Bytes(out.begin(), out.end());
}

std::string parse_error(const Bytes& bytes, const std::string& source = "in.safetensors") {
  try {
    st::parse(bytes, source);
  } catch (const nn::SafetensorsError& e) {
    return e.what();
  }
  return "(no error)";
}

// Values whose bits a sloppy codec would lose: signed zero, a NaN payload,
// infinities, the smallest denormal, the extremes.
template <typename T>
autograd::Matrix<T> special_values() {
  using L = std::numeric_limits<T>;
  using Bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
  autograd::Matrix<T> m(2, 4);
  m << T(-0.0), std::bit_cast<T>(static_cast<Bits>(std::bit_cast<Bits>(L::quiet_NaN()) | 0x5)), L::infinity(),
      -L::infinity(), L::denorm_min(), L::max(), L::lowest(), L::epsilon();
  return m;
}

// A small module shaped like ours: a Linear-style weight and bias, an
// LSTMCell-style child, and a one-row parameter that is not a bias.
template <typename T>
class WeightsCell : public nn::BasicModule<T> {
 public:
  explicit WeightsCell(std::mt19937_64& rng) {
    this->register_parameter("weight_ih", Tensor::leaf(random_matrix<T>(8, 3, rng)));
    this->register_parameter("weight_hh", Tensor::leaf(random_matrix<T>(8, 2, rng)));
    this->register_parameter("bias_ih", Tensor::leaf(random_matrix<T>(1, 8, rng)));
    this->register_parameter("bias_hh", Tensor::leaf(random_matrix<T>(1, 8, rng)));
  }
  using Tensor = autograd::BasicTensor<T>;
};

template <typename T>
class WeightsNet : public nn::BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  explicit WeightsNet(std::uint64_t seed, Eigen::Index out = 4) : rng_(seed), memory_(rng_) {
    this->register_parameter("weight", Tensor::leaf(random_matrix<T>(out, 3, rng_)));
    this->register_parameter("bias", Tensor::leaf(random_matrix<T>(1, out, rng_)));
    this->register_module("memory", memory_);
    this->register_parameter("scale", Tensor::leaf(special_values<T>().topRows(1).eval()));
  }

 private:
  std::mt19937_64 rng_;
  WeightsCell<T> memory_;
};

// --- the layout, pinned by hand ---------------------------------------------------

// The bytes of a two-tensor F32 file with metadata, written out by hand from
// the specification: u64 LE header length, compact JSON with __metadata__
// first, padded with spaces to a multiple of 8, then little-endian data.
Bytes hand_built_f32_file() {
  const std::string header =
      R"({"__metadata__":{"format":"pt"},"weight":{"dtype":"F32","shape":[1,2],"data_offsets":[0,8]},)"
      R"("bias":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}})"
      "   ";                                          // 149 bytes of JSON + 3 spaces = 152
  const std::string length("\x98\0\0\0\0\0\0\0", 8);  // 152, u64 little-endian
  const std::string data(
      "\x00\x00\x80\x3f"   // 1.0f
      "\x00\x00\x00\xc0"   // -2.0f
      "\x00\x00\x00\x3f",  // 0.5f
      12);
  const std::string file = length + header + data;
  return Bytes(file.begin(), file.end());
}

TEST(SafetensorsFormat, SerializeWritesTheHandBuiltBytes) {
  autograd::Matrix<float> w(1, 2);
  w << 1.0f, -2.0f;
  autograd::Matrix<float> b(1, 1);
  b << 0.5f;
  const Bytes bytes =
      st::serialize({{"weight", st::Tensor::matrix(w)}, {"bias", st::Tensor::vector(b)}}, {{"format", "pt"}});
  EXPECT_EQ(bytes, hand_built_f32_file());
}

TEST(SafetensorsFormat, ParsesTheHandBuiltBytes) {
  const st::File f = st::parse(hand_built_f32_file(), "hand");
  ASSERT_EQ(f.metadata.size(), 1u);
  EXPECT_EQ(f.metadata[0], (std::pair<std::string, std::string>{"format", "pt"}));
  ASSERT_EQ(f.tensors.size(), 2u);
  EXPECT_EQ(f.tensors[0].first, "weight");
  EXPECT_EQ(f.tensors[0].second.dtype(), st::Dtype::F32);
  EXPECT_EQ(f.tensors[0].second.shape(), (std::vector<std::uint64_t>{1, 2}));
  EXPECT_EQ(f.tensors[0].second.value<float>()(0, 0), 1.0f);
  EXPECT_EQ(f.tensors[0].second.value<float>()(0, 1), -2.0f);
  EXPECT_EQ(f.tensors[1].first, "bias");
  EXPECT_EQ(f.tensors[1].second.rank(), 1);
  EXPECT_EQ(f.tensors[1].second.shape(), (std::vector<std::uint64_t>{1}));
  EXPECT_EQ(f.tensors[1].second.rows(), 1);
  EXPECT_EQ(f.tensors[1].second.value<float>()(0, 0), 0.5f);
}

TEST(SafetensorsFormat, F64ScalarWithoutMetadataMatchesHandBuiltBytes) {
  const std::string header = R"({"x":{"dtype":"F64","shape":[],"data_offsets":[0,8]}})"
                             "   ";  // 53 + 3 = 56
  const std::string file =
      std::string("\x38\0\0\0\0\0\0\0", 8) + header + std::string("\x00\x00\x00\x00\x00\x00\xf8\x3f", 8);  // 1.5
  const Bytes expected(file.begin(), file.end());
  EXPECT_EQ(st::serialize({{"x", st::Tensor::scalar(1.5)}}), expected);
  const st::File f = st::parse(expected, "hand");
  ASSERT_EQ(f.tensors.size(), 1u);
  EXPECT_EQ(f.tensors[0].second.rank(), 0);
  EXPECT_EQ(f.tensors[0].second.value<double>()(0, 0), 1.5);
  EXPECT_TRUE(f.metadata.empty());
}

// Other writers (PyTorch's save_file) order header keys and data freely and
// may add whitespace; the data order is what counts.
TEST(SafetensorsFormat, ParsesAnyKeyOrderAndWhitespace) {
  const std::string header =
      "{ \"weight\" : {\"data_offsets\": [4, 12], \"shape\": [2], \"dtype\": \"F32\"},\n"
      "  \"bias\": {\"shape\": [1], \"dtype\": \"F32\", \"data_offsets\": [0, 4]} }  ";
  const Bytes data = {0x00, 0x00, 0x00, 0x3f, 0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x00, 0xc0};
  const st::File f = st::parse(make_file(header, data), "torch");
  ASSERT_EQ(f.tensors.size(), 2u);
  EXPECT_EQ(f.tensors[0].first, "bias");  // data order
  EXPECT_EQ(f.tensors[0].second.value<float>()(0, 0), 0.5f);
  EXPECT_EQ(f.tensors[1].first, "weight");
  EXPECT_EQ(f.tensors[1].second.value<float>()(0, 1), -2.0f);
}

TEST(SafetensorsFormat, HeaderIsPaddedToEightBytes) {
  std::mt19937_64 rng(3);
  for (int len = 1; len <= 16; ++len) {
    const Bytes b = st::serialize(
        {{std::string(static_cast<std::size_t>(len), 'n'), st::Tensor::matrix(random_matrix<float>(1, 1, rng))}});
    std::uint64_t n = 0;
    for (int i = 0; i < 8; ++i) n |= std::uint64_t{b[static_cast<std::size_t>(i)]} << (8 * i);
    EXPECT_EQ(n % 8, 0u) << len;
    EXPECT_EQ(b.size(), 8 + n + 4);
  }
}

// --- round trips ---------------------------------------------------------------

template <typename T>
void tensors_round_trip() {
  std::mt19937_64 rng(11);
  const st::NamedTensors tensors = {
      {"a.weight", st::Tensor::matrix(random_matrix<T>(5, 7, rng))},
      {"a.bias", st::Tensor::vector(random_matrix<T>(1, 5, rng))},
      {"special", st::Tensor::matrix(special_values<T>())},
      {"empty_rows", st::Tensor::matrix(autograd::Matrix<T>(0, 3))},
      {"empty_cols", st::Tensor::matrix(autograd::Matrix<T>(2, 0))},
      {"step", st::Tensor::scalar(T(42))},
      {"unicode \xc3\xa9", st::Tensor::matrix(random_matrix<T>(1, 1, rng))},
  };
  const st::Metadata md = {{"z", "last"}, {"a", "line\nbreak \"quoted\" \xe2\x82\xac"}, {"empty", ""}};
  TempDir dir;
  const std::string path = dir.file("t.safetensors");
  st::save(path, tensors, md);
  const st::File f = st::load(path);
  EXPECT_EQ(f.metadata, md);
  ASSERT_EQ(f.tensors.size(), tensors.size());
  for (std::size_t i = 0; i < tensors.size(); ++i) {
    EXPECT_EQ(f.tensors[i].first, tensors[i].first);
    EXPECT_EQ(f.tensors[i].second.dtype(), tensors[i].second.dtype());
    EXPECT_EQ(f.tensors[i].second.rank(), tensors[i].second.rank());
    EXPECT_EQ(f.tensors[i].second.shape(), tensors[i].second.shape());
    EXPECT_TRUE(bit_equal(f.tensors[i].second.template value<T>(), tensors[i].second.template value<T>()))
        << tensors[i].first;
  }
  // Writing what was read gives the same bytes.
  EXPECT_EQ(st::serialize(f.tensors, f.metadata), read_bytes(path));
}

TEST(SafetensorsRoundTrip, FloatIsBitExact) { tensors_round_trip<float>(); }
TEST(SafetensorsRoundTrip, DoubleIsBitExact) { tensors_round_trip<double>(); }

TEST(SafetensorsRoundTrip, MixedDtypesInOneFile) {
  std::mt19937_64 rng(5);
  const auto f32 = random_matrix<float>(3, 2, rng);
  const auto f64 = random_matrix<double>(2, 3, rng);
  const st::File f = st::parse(st::serialize({{"f", st::Tensor::matrix(f32)}, {"d", st::Tensor::matrix(f64)}}), "m");
  EXPECT_TRUE(bit_equal(f.tensors[0].second.value<float>(), f32));
  EXPECT_TRUE(bit_equal(f.tensors[1].second.value<double>(), f64));
  EXPECT_THROW(f.tensors[0].second.value<double>(), nn::SafetensorsError);
  EXPECT_TRUE(bit_equal(f.tensors[0].second.cast<double>(), f32.cast<double>().eval()));
}

TEST(SafetensorsTensor, VectorNeedsOneRow) {
  EXPECT_THROW(st::Tensor::vector(autograd::Matrix<float>(2, 3)), nn::SafetensorsError);
}

TEST(SafetensorsSerialize, RejectsBadNames) {
  const st::Tensor t = st::Tensor::scalar(1.0f);
  EXPECT_TRUE(contains(
      [&] {
        try {
          st::serialize({{"a", t}, {"a", t}});
        } catch (const nn::SafetensorsError& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      "duplicate tensor name 'a'"));
  EXPECT_THROW(st::serialize({{"", t}}), nn::SafetensorsError);
  EXPECT_THROW(st::serialize({{"__metadata__", t}}), nn::SafetensorsError);
  EXPECT_THROW(st::serialize({{"bad \xff utf8", t}}), nn::SafetensorsError);
  EXPECT_THROW(st::serialize({{"a", t}}, {{"k", "v"}, {"k", "w"}}), nn::SafetensorsError);
  EXPECT_THROW(st::serialize({{"a", t}}, {{"k", "\xc3"}}), nn::SafetensorsError);
}

// --- strict validation ---------------------------------------------------------------

const Bytes kFour = {0, 0, 0x80, 0x3f};  // one F32 element

TEST(SafetensorsValidation, ShortFile) {
  EXPECT_TRUE(contains(parse_error({}), "file is 0 bytes, shorter than the 8-byte header length"));
  EXPECT_TRUE(contains(parse_error({1, 2, 3}), "'in.safetensors': file is 3 bytes"));
}

TEST(SafetensorsValidation, HeaderLength) {
  EXPECT_TRUE(contains(parse_error({0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, '{', '}'}),
                       "header length 18446744073709551615 (file bytes 0..8) exceeds the limit of 100000000"));
  EXPECT_TRUE(contains(parse_error({100, 0, 0, 0, 0, 0, 0, 0, '{', '}'}),
                       "header length 100 (file bytes 0..8) exceeds the 2 bytes after the length field"));
  EXPECT_TRUE(contains(parse_error({0, 0, 0, 0, 0, 0, 0, 0}), "does not start with '{'"));
  EXPECT_TRUE(contains(parse_error(make_file(" {}", {})), "does not start with '{'"));
}

TEST(SafetensorsValidation, EmptyHeaderObjectIsAnEmptyFile) {
  const st::File f = st::parse(make_file("{}", {}), "e");
  EXPECT_TRUE(f.tensors.empty());
  EXPECT_TRUE(f.metadata.empty());
  EXPECT_TRUE(contains(parse_error(make_file("{}", {1})), "the tensors cover 0 of the 1 data bytes"));
}

TEST(SafetensorsValidation, NotJson) {
  EXPECT_TRUE(contains(parse_error(make_file("{", {})), "header is not valid JSON"));
  EXPECT_TRUE(contains(parse_error(make_file("{\"a\":1,}", {})), "tensor 'a': expected an object, found a number"));
  EXPECT_TRUE(contains(parse_error(make_file("{} x", {})), "header is not valid JSON"));
  EXPECT_TRUE(contains(parse_error(make_file("{\"\xff\":{}}", {})), "header is not valid JSON"));
  EXPECT_TRUE(contains(parse_error(make_file("{\"a\"://c\n{}}", {})), "header is not valid JSON"));
  // Deep nesting stops at the first level the format does not have.
  EXPECT_TRUE(contains(parse_error(make_file("{\"a\":" + std::string(100000, '['), {})),
                       "tensor 'a': expected an object, found an array"));
}

TEST(SafetensorsValidation, EntryFields) {
  auto entry = [](const std::string& fields) { return make_file("{\"t\":{" + fields + "}}", kFour); };
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":"F32","shape":[1])")), "tensor 't': missing field 'data_offsets'"));
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":"F32","dtype":"F32","shape":[1],"data_offsets":[0,4])")),
                       "tensor 't': duplicate field 'dtype'"));
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":"F32","shape":[1],"data_offsets":[0,4],"x":1)")),
                       "tensor 't': unknown field 'x'"));
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":32,"shape":[1],"data_offsets":[0,4])")),
                       "tensor 't' field 'dtype': expected a string, found a number"));
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":"F32","shape":[-1],"data_offsets":[0,4])")),
                       "tensor 't' field 'shape' must hold non-negative integers, found a negative number"));
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":"F32","shape":[1.5],"data_offsets":[0,4])")), "found 1.5"));
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":"F32","shape":[1],"data_offsets":[0,18446744073709551616])")),
                       "field 'data_offsets' must hold non-negative integers below 2^64"));
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":"F32","shape":[1,1,1],"data_offsets":[0,4])")),
                       "has more than 2 entries; only tensors of rank 0, 1 and 2 are supported"));
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":"F32","shape":[1],"data_offsets":[0,4,4])")),
                       "must have exactly 2 entries"));
  EXPECT_TRUE(
      contains(parse_error(entry(R"("dtype":"F32","shape":[1],"data_offsets":[4])")), "must have exactly 2 entries"));
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":"F32","shape":[[1]],"data_offsets":[0,4])")),
                       "expected a non-negative integer, found an array"));
  EXPECT_TRUE(contains(parse_error(entry(R"("dtype":"F32","shape":null,"data_offsets":[0,4])")), "found null"));
}

TEST(SafetensorsValidation, Dtypes) {
  EXPECT_TRUE(contains(parse_error(make_file(R"({"h":{"dtype":"F16","shape":[2],"data_offsets":[0,4]}})", kFour)),
                       "tensor 'h': dtype 'F16' is not supported (only F32 and F64)"));
  EXPECT_TRUE(contains(parse_error(make_file(R"({"h":{"dtype":"f32","shape":[1],"data_offsets":[0,4]}})", kFour)),
                       "tensor 'h': unknown dtype 'f32'"));
}

TEST(SafetensorsValidation, OffsetsAndSizes) {
  EXPECT_TRUE(contains(parse_error(make_file(R"({"t":{"dtype":"F32","shape":[1],"data_offsets":[4,0]}})", kFour)),
                       "tensor 't': data_offsets [4, 0] end before begin"));
  const Bytes far = make_file(R"({"t":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})", kFour);
  EXPECT_TRUE(contains(parse_error(far),
                       "tensor 't': data_offsets [0, 8] reach file byte 62 + 8, past the end of "
                       "the 4-byte data buffer (file size 66; truncated?)"));
  EXPECT_TRUE(contains(parse_error(make_file(R"({"t":{"dtype":"F64","shape":[1],"data_offsets":[0,4]}})", kFour)),
                       "data_offsets [0, 4] span 4 bytes, but shape [1] of F64 needs 8"));
  EXPECT_TRUE(contains(
      parse_error(make_file(R"({"t":{"dtype":"F32","shape":[4294967296,4294967296],"data_offsets":[0,4]}})", kFour)),
      "has more elements than fit in 64 bits"));
  EXPECT_TRUE(contains(
      parse_error(make_file(R"({"t":{"dtype":"F64","shape":[4611686018427387904,2],"data_offsets":[0,4]}})", kFour)),
      "needs more bytes than fit in 64 bits"));
  EXPECT_TRUE(contains(
      parse_error(make_file(R"({"t":{"dtype":"F32","shape":[0,18446744073709551615],"data_offsets":[0,0]}})", {})),
      "has a dimension too large to index"));
}

TEST(SafetensorsValidation, TensorsMustTileTheBuffer) {
  const Bytes twelve(12, 0);
  EXPECT_TRUE(contains(parse_error(make_file(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                                             R"("b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
                                             twelve)),
                       "tensor 'b': data_offsets begin at buffer byte 4 (file byte "));
  EXPECT_TRUE(contains(parse_error(make_file(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                                             R"("b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
                                             twelve)),
                       "(overlap)"));
  EXPECT_TRUE(contains(parse_error(make_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},)"
                                             R"("b":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}})",
                                             twelve)),
                       "tensor 'b': data_offsets begin at buffer byte 8"));
  EXPECT_TRUE(contains(parse_error(make_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},)"
                                             R"("b":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}})",
                                             twelve)),
                       "(a gap)"));
  EXPECT_TRUE(contains(parse_error(make_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", Bytes(8, 0))),
                       "the tensors cover 4 of the 8 data bytes; file bytes 66..70 belong to no tensor"));
  // Zero-sized tensors may sit anywhere a tensor boundary is.
  const st::File f = st::parse(make_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},)"
                                         R"("e":{"dtype":"F32","shape":[0,3],"data_offsets":[4,4]}})",
                                         kFour),
                               "z");
  EXPECT_EQ(f.tensors.size(), 2u);
}

TEST(SafetensorsValidation, DuplicatesAndMetadata) {
  EXPECT_TRUE(contains(parse_error(make_file(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},)"
                                             R"("a":{"dtype":"F32","shape":[0],"data_offsets":[4,4]}})",
                                             kFour)),
                       "duplicate tensor name 'a'"));
  EXPECT_TRUE(
      contains(parse_error(make_file(R"({"__metadata__":{"k":"v","k":"w"}})", {})), "duplicate __metadata__ key 'k'"));
  EXPECT_TRUE(
      contains(parse_error(make_file(R"({"__metadata__":{},"__metadata__":{}})", {})), "__metadata__ appears twice"));
  EXPECT_TRUE(contains(parse_error(make_file(R"({"__metadata__":{"k":1}})", {})),
                       "__metadata__ key 'k': expected a string value, found a number"));
  EXPECT_TRUE(contains(parse_error(make_file(R"({"__metadata__":"x"})", {})), "expected an object, found a string"));
}

// Every prefix of a valid file is rejected, and no mutation of one crashes or
// throws anything but SafetensorsError (ASan/UBSan builds check the rest).
TEST(SafetensorsValidation, TruncationsAndMutationsNeverCrash) {
  std::mt19937_64 rng(7);
  const Bytes good = st::serialize({{"w", st::Tensor::matrix(random_matrix<double>(2, 3, rng))},
                                    {"b", st::Tensor::vector(random_matrix<float>(1, 3, rng))}},
                                   {{"k", "v"}});
  for (std::size_t len = 0; len < good.size(); ++len) {
    EXPECT_THROW(st::parse(std::span(good.data(), len), "cut"), nn::SafetensorsError) << len;
  }
  auto survive = [](const Bytes& b) {
    try {
      st::parse(b, "mutant");
    } catch (const nn::SafetensorsError&) {
    }
  };
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (unsigned mask : {0x01u, 0x02u, 0x04u, 0x08u, 0x10u, 0x20u, 0x40u, 0x80u, 0xffu}) {
      Bytes b = good;
      b[i] ^= static_cast<unsigned char>(mask);
      ASSERT_NO_FATAL_FAILURE(survive(b));
    }
  }
  std::uniform_int_distribution<std::size_t> pos(0, good.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int trial = 0; trial < 3000; ++trial) {
    Bytes b = good;
    for (int k = 0; k < 1 + trial % 6; ++k) b[pos(rng)] = static_cast<unsigned char>(byte(rng));
    survive(b);
  }
}

// --- files and atomic writes ----------------------------------------------------------

TEST(SafetensorsFiles, LoadErrorsNameThePath) {
  TempDir dir;
  try {
    st::load(dir.file("missing.safetensors"));
    FAIL() << "no error";
  } catch (const nn::SafetensorsError& e) {
    EXPECT_TRUE(contains(e.what(), "missing.safetensors': cannot open: No such file or directory"));
  }
  try {
    st::load(dir.file(""));
    FAIL() << "no error";
  } catch (const nn::SafetensorsError& e) {
    EXPECT_TRUE(contains(e.what(), "not a regular file"));
  }
  write_bytes(dir.file("short.safetensors"), {1, 2});
  try {
    st::load(dir.file("short.safetensors"));
    FAIL() << "no error";
  } catch (const nn::SafetensorsError& e) {
    EXPECT_TRUE(contains(e.what(), "short.safetensors': file is 2 bytes"));
  }
}

TEST(SafetensorsFiles, SaveReplacesTheFileByRename) {
  TempDir dir;
  const std::string path = dir.file("w.safetensors");
  st::save(path, {{"a", st::Tensor::scalar(1.0f)}});
  const Bytes old_bytes = read_bytes(path);
  // A hard link keeps the old inode: an in-place overwrite would change it.
  ASSERT_EQ(::link(path.c_str(), dir.file("old-link").c_str()), 0);
  struct stat before {};
  ASSERT_EQ(::stat(path.c_str(), &before), 0);
  st::save(path, {{"a", st::Tensor::scalar(2.0f)}, {"b", st::Tensor::scalar(3.0)}});
  struct stat after {};
  ASSERT_EQ(::stat(path.c_str(), &after), 0);
  EXPECT_NE(before.st_ino, after.st_ino);
  EXPECT_EQ(read_bytes(dir.file("old-link")), old_bytes);
  EXPECT_EQ(st::load(path).tensors.size(), 2u);
  std::vector<std::string> entries = dir.entries();
  std::sort(entries.begin(), entries.end());
  EXPECT_EQ(entries, (std::vector<std::string>{"old-link", "w.safetensors"}));  // no temporary left
}

TEST(SafetensorsFiles, FailedWriteLeavesTheOldFileAndNoTemporary) {
  TempDir dir;
  const std::string path = dir.file("w.safetensors");
  st::save(path, {{"a", st::Tensor::scalar(1.0f)}});
  const Bytes old_bytes = read_bytes(path);

  // The write fails midway: the file size limit stops it after 4096 bytes
  // (EFBIG; SIGXFSZ ignored so the process survives), as a full disk would.
  const st::NamedTensors big = {{"big", st::Tensor::matrix<double>(autograd::Matrix<double>::Ones(100, 100))}};
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  auto* old_handler = ::signal(SIGXFSZ, SIG_IGN);
  rlimit small = saved;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message;
  try {
    st::save(path, big);
  } catch (const nn::SafetensorsError& e) {
    message = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &saved);
  ::signal(SIGXFSZ, old_handler);

  EXPECT_TRUE(contains(message, "write failed (4096 of 80080 bytes written) on"));
  EXPECT_TRUE(contains(message, "File too large"));
  EXPECT_EQ(read_bytes(path), old_bytes);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"w.safetensors"});
}

TEST(SafetensorsFiles, FailedRenameRemovesTheTemporary) {
  TempDir dir;
  fs::create_directory(dir.file("a-directory"));
  try {
    st::save(dir.file("a-directory"), {{"a", st::Tensor::scalar(1.0f)}});
    FAIL() << "no error";
  } catch (const nn::SafetensorsError& e) {
    EXPECT_TRUE(contains(e.what(), "cannot rename over it"));
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"a-directory"});
  try {
    st::save(dir.file("no-such-dir/w.safetensors"), {{"a", st::Tensor::scalar(1.0f)}});
    FAIL() << "no error";
  } catch (const nn::SafetensorsError& e) {
    EXPECT_TRUE(contains(e.what(), "cannot create temporary file"));
  }
}

// --- modules -----------------------------------------------------------------------

TEST(SafetensorsModules, BiasRule) {
  EXPECT_TRUE(st::is_bias_name("bias"));
  EXPECT_TRUE(st::is_bias_name("actor.bias"));
  EXPECT_TRUE(st::is_bias_name("memory.lstm.bias_ih"));
  EXPECT_TRUE(st::is_bias_name("bias_hh_l0"));
  EXPECT_FALSE(st::is_bias_name("biased"));
  EXPECT_FALSE(st::is_bias_name("bias.weight"));
  EXPECT_FALSE(st::is_bias_name("actor.weight"));
}

TEST(SafetensorsModules, SaveWeightsWritesPyTorchShapes) {
  TempDir dir;
  WeightsNet<float> net(1);
  nn::save_weights(net, dir.file("net.safetensors"), {{"format", "pt"}});
  const st::File f = st::load(dir.file("net.safetensors"));
  std::vector<std::pair<std::string, std::vector<std::uint64_t>>> shapes;
  for (const auto& [name, t] : f.tensors) {
    EXPECT_EQ(t.dtype(), st::Dtype::F32);
    shapes.emplace_back(name, t.shape());
  }
  using S = std::vector<std::uint64_t>;
  EXPECT_EQ(shapes, (std::vector<std::pair<std::string, S>>{{"weight", S{4, 3}},
                                                            {"bias", S{4}},
                                                            {"scale", S{1, 4}},
                                                            {"memory.weight_ih", S{8, 3}},
                                                            {"memory.weight_hh", S{8, 2}},
                                                            {"memory.bias_ih", S{8}},
                                                            {"memory.bias_hh", S{8}}}));
  EXPECT_EQ(f.metadata, (st::Metadata{{"format", "pt"}}));
}

template <typename T>
void weights_round_trip() {
  TempDir dir;
  WeightsNet<T> a(1), b(2);
  nn::save_weights(a, dir.file("a.safetensors"));
  nn::load_weights(b, dir.file("a.safetensors"));
  expect_same_parameters<T>(a, b);
}

TEST(SafetensorsModules, FloatWeightsRoundTripBitExactly) { weights_round_trip<float>(); }
TEST(SafetensorsModules, DoubleWeightsRoundTripBitExactly) { weights_round_trip<double>(); }

TEST(SafetensorsModules, LoadWeightsCastsLikeLoadStateDict) {
  TempDir dir;
  WeightsNet<double> d(1);
  WeightsNet<float> f(2);
  nn::save_weights(d, dir.file("d.safetensors"));
  nn::load_weights(f, dir.file("d.safetensors"));
  const auto pd = d.named_parameters();
  const auto pf = f.named_parameters();
  for (std::size_t i = 0; i < pd.size(); ++i) {
    EXPECT_TRUE(bit_equal(pf[i].second.value(), pd[i].second.value().template cast<float>().eval())) << pd[i].first;
  }
  WeightsNet<double> back(3);
  nn::save_weights(f, dir.file("f.safetensors"));
  nn::load_weights(back, dir.file("f.safetensors"));
  for (std::size_t i = 0; i < pd.size(); ++i) {
    EXPECT_TRUE(
        bit_equal(back.named_parameters()[i].second.value(), pf[i].second.value().template cast<double>().eval()));
  }
}

// A file another writer (PyTorch) made: 2-D biases and 1-D ones both load.
TEST(SafetensorsModules, LoadsRowsGivenAsOneOrTwoDimensions) {
  TempDir dir;
  WeightsNet<float> a(1), b(2);
  st::NamedTensors tensors;
  for (const auto& [name, p] : a.named_parameters()) {
    tensors.emplace_back(name,
                         name == "scale" ? st::Tensor::vector<float>(p.value()) : st::Tensor::matrix<float>(p.value()));
  }
  st::save(dir.file("x.safetensors"), tensors);
  nn::load_weights(b, dir.file("x.safetensors"));
  expect_same_parameters<float>(a, b);
}

std::string load_error(nn::BasicModule<float>& m, const std::string& path) {
  try {
    nn::load_weights(m, path);
  } catch (const nn::SafetensorsError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(SafetensorsModules, MismatchesAreClearErrorsAndLeaveTheModuleUnchanged) {
  TempDir dir;
  WeightsNet<float> net(1);
  const std::string path = dir.file("net.safetensors");
  auto tensors = st::module_tensors(net);
  auto index = [&](const std::string& name) {
    for (std::size_t i = 0; i < tensors.size(); ++i) {
      if (tensors[i].first == name) return i;
    }
    throw std::runtime_error("no tensor " + name);
  };

  WeightsNet<float> target(2);
  WeightsNet<float> pristine(2);

  auto without = tensors;
  without.erase(without.begin() + static_cast<std::ptrdiff_t>(index("memory.bias_hh")));
  without.emplace_back("extra", st::Tensor::scalar(1.0f));
  st::save(path, without);
  const std::string names = load_error(target, path);
  EXPECT_TRUE(contains(names, "load_weights: '" + path + "': tensor names do not match the module's parameters"));
  EXPECT_TRUE(contains(names, "missing: memory.bias_hh; unexpected: extra"));
  expect_same_parameters<float>(target, pristine);

  WeightsNet<float> wide(1, 5);
  nn::save_weights(wide, path);
  EXPECT_TRUE(contains(load_error(target, path), "': tensor 'weight' has shape [5, 3] but the parameter is [4 x 3]"));
  expect_same_parameters<float>(target, pristine);

  auto wrong_row = tensors;
  wrong_row[index("scale")].second = st::Tensor::vector(autograd::Matrix<float>(1, 3));  // scale is [1 x 4]
  st::save(path, wrong_row);
  EXPECT_TRUE(contains(load_error(target, path), "tensor 'scale' has shape [3] but the parameter is [1 x 4]"));

  auto one_d_matrix = tensors;
  one_d_matrix[index("weight")].second = st::Tensor::vector(autograd::Matrix<float>(1, 12));  // weight is [4 x 3]
  st::save(path, one_d_matrix);
  EXPECT_TRUE(contains(load_error(target, path), "tensor 'weight' has shape [12] but the parameter is [4 x 3]"));
  expect_same_parameters<float>(target, pristine);

  EXPECT_TRUE(contains(load_error(target, dir.file("nothing")), "nothing': cannot open"));
}

TEST(SafetensorsModules, AssignWithoutCastRejectsOtherDtype) {
  WeightsNet<double> d(1);
  WeightsNet<float> f(2);
  try {
    st::assign_parameters(f, st::module_tensors(d), /*allow_cast=*/false, "ctx: ");
    FAIL() << "no error";
  } catch (const nn::SafetensorsError& e) {
    EXPECT_TRUE(contains(e.what(), "ctx: tensor 'weight' is F64 but the module holds F32"));
  }
}

}  // namespace
