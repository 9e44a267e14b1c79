// Tests of nn/checkpoint.h: bit-exact round trips of every part, detection of
// truncated and corrupted files, mismatch errors, atomic replacement, and
// finding the newest valid checkpoint in a folder.

#include "nn/checkpoint.h"

#include <signal.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <zlib.h>

#include "autograd/ops.h"
#include "nn/linear.h"
#include "nn/lstm.h"
#include "nn/optim/adam.h"
#include "nn_test_util.h"

namespace {

namespace st = nn::safetensors;
namespace fs = std::filesystem;
using nn::Checkpoint;
using nn::CheckpointError;
using nn_test::bit_equal;
using nn_test::Bytes;
using nn_test::contains;
using nn_test::expect_same_parameters;
using nn_test::random_matrix;
using nn_test::read_bytes;
using nn_test::TempDir;
using nn_test::write_bytes;

// A module with a Linear-style weight/bias and an LSTM-style child.
template <typename T>
class Cell : public nn::BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  explicit Cell(std::mt19937_64& rng) {
    this->register_parameter("weight_ih", Tensor::leaf(random_matrix<T>(4, 2, rng)));
    this->register_parameter("bias_ih", Tensor::leaf(random_matrix<T>(1, 4, rng)));
  }
};

template <typename T>
class Net : public nn::BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  explicit Net(std::uint64_t seed, Eigen::Index out = 3) : rng_(seed), memory_(rng_) {
    this->register_parameter("weight", Tensor::leaf(random_matrix<T>(out, 2, rng_)));
    this->register_parameter("bias", Tensor::leaf(random_matrix<T>(1, out, rng_)));
    this->register_module("memory", memory_);
  }

 private:
  std::mt19937_64 rng_;
  Cell<T> memory_;
};

// A test-only optimizer: SGD with momentum, state "<p>.momentum_buffer" and
// "<p>.step" for every parameter, and a strict load_state.
template <typename T>
class Momentum : public nn::optim::Optimizer<T> {
 public:
  using Base = nn::optim::Optimizer<T>;
  Momentum(std::vector<std::pair<std::string, typename Base::Tensor>> params, double lr)
      : Base(std::move(params)), lr_(lr) {
    for (const auto& [n, p] : this->params_) {
      buffers_.push_back(autograd::Matrix<T>::Zero(p.rows(), p.cols()));
      steps_.push_back(0);
    }
  }
  void step() override {
    for (std::size_t i = 0; i < this->params_.size(); ++i) {
      auto& p = this->params_[i].second;
      if (!p.has_grad()) continue;
      buffers_[i] = T(0.9) * buffers_[i] + p.grad();
      p.value() -= static_cast<T>(lr_) * buffers_[i];
      ++steps_[i];
    }
  }
  nn::optim::NamedMatrices<T> state() const override {
    nn::optim::NamedMatrices<T> out;
    for (std::size_t i = 0; i < this->params_.size(); ++i) {
      out.emplace_back(this->params_[i].first + ".momentum_buffer", buffers_[i]);
      out.emplace_back(this->params_[i].first + ".step", autograd::Matrix<T>::Constant(1, 1, steps_[i]));
    }
    return out;
  }
  void load_state(const nn::optim::NamedMatrices<T>& state) override {
    const auto expected = this->state();
    if (state.size() != expected.size()) throw nn::Error("Momentum::load_state: wrong number of entries");
    for (std::size_t i = 0; i < state.size(); ++i) {
      if (state[i].first != expected[i].first) {
        throw nn::Error("Momentum::load_state: unexpected entry '" + state[i].first + "'");
      }
      if (state[i].second.rows() != expected[i].second.rows() || state[i].second.cols() != expected[i].second.cols()) {
        throw nn::Error("Momentum::load_state: entry '" + state[i].first + "' has the wrong shape");
      }
    }
    for (std::size_t i = 0; i < this->params_.size(); ++i) {
      buffers_[i] = state[2 * i].second;
      steps_[i] = state[2 * i + 1].second(0, 0);
    }
  }
  double lr() const override { return lr_; }
  void set_lr(double lr) override { lr_ = lr; }

 private:
  double lr_;
  std::vector<autograd::Matrix<T>> buffers_;
  std::vector<T> steps_;
};

// Gives every parameter a gradient of the parameter itself and steps.
template <typename T>
void train_steps(nn::BasicModule<T>& m, Momentum<T>& opt, int n) {
  for (int k = 0; k < n; ++k) {
    for (auto& p : m.parameters()) p.mutable_grad() = p.value();
    opt.step();
  }
}

template <typename T>
void expect_same_state(const nn::optim::Optimizer<T>& a, const nn::optim::Optimizer<T>& b) {
  const auto sa = a.state();
  const auto sb = b.state();
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sa[i].first, sb[i].first);
    EXPECT_TRUE(bit_equal(sa[i].second, sb[i].second)) << sa[i].first;
  }
  EXPECT_EQ(a.lr(), b.lr());
}

std::string all_bytes() {
  std::string s;
  for (int c = 0; c < 256; ++c) s.push_back(static_cast<char>(c));
  return s;
}

const std::string kConfig = "[train]\nlr = 1e-3 # \"quoted\"\nname = \"caf\xc3\xa9\"\n";

// A small checkpoint with every part, for the corruption tests.
Bytes small_checkpoint() {
  Net<float> net(1);
  Momentum<float> opt(net.named_parameters(), 0.25);
  train_steps(net, opt, 1);
  Checkpoint ck;
  ck.add_module("bob", net);
  ck.add_optimizer("bob", opt);
  ck.set_counter("episode", 7);
  ck.set_blob("rng", std::string("\x01\x00\xff", 3));
  ck.set_meta("config", "a = 1");
  return ck.to_bytes();
}

std::string load_error(const Bytes& bytes, const std::string& source = "ck.safetensors") {
  try {
    Checkpoint::from_bytes(bytes, source);
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "(no error)";
}

// The CRC as docs/checkpoints.md specifies it: zlib's crc32 over the whole
// file with the 8 digits at file offset 38 read as "00000000".
void fix_crc(Bytes& b) {
  const std::size_t at = 38;
  std::memcpy(b.data() + at, "00000000", 8);
  const uLong crc = crc32_z(crc32_z(0L, Z_NULL, 0), b.data(), b.size());
  char digits[9];
  std::snprintf(digits, sizeof digits, "%08lx", crc);
  std::memcpy(b.data() + at, digits, 8);
}

// A checkpoint-shaped safetensors file with the given metadata after the
// msp.crc32 entry and a valid CRC: for checks that come after the CRC.
Bytes crafted(const st::Metadata& metadata, const st::NamedTensors& tensors = {}) {
  st::Metadata md = {{"msp.crc32", "00000000"}};
  md.insert(md.end(), metadata.begin(), metadata.end());
  Bytes b = st::serialize(tensors, md);
  fix_crc(b);
  return b;
}

const st::Metadata kHead = {{"msp.format", "msp-checkpoint"}, {"msp.version", "1"}};

st::Metadata head_plus(const st::Metadata& more) {
  st::Metadata md = kHead;
  md.insert(md.end(), more.begin(), more.end());
  return md;
}

// --- round trips ------------------------------------------------------------------

template <typename T>
void round_trip() {
  TempDir dir;
  Net<T> alice(1), bob(2);
  Momentum<T> adam(bob.named_parameters(), 0.125);
  train_steps(bob, adam, 3);
  std::mt19937_64 rng(99);
  rng.discard(17);
  std::ostringstream rng_text;
  rng_text << rng;

  Checkpoint ck;
  ck.add_module("alice", alice);
  ck.add_module("bob", bob);
  ck.add_optimizer("bob", adam);
  ck.set_counter("episode", 1234);
  ck.set_counter("min", std::numeric_limits<std::int64_t>::min());
  ck.set_counter("max", std::numeric_limits<std::int64_t>::max());
  ck.set_blob("rng.env", rng_text.str());
  ck.set_blob("bytes", all_bytes());
  ck.set_blob("empty", "");
  ck.set_meta("config", kConfig);
  const std::string path = dir.file("ck.safetensors");
  ck.save(path);

  const Checkpoint back = Checkpoint::load(path);
  EXPECT_EQ(back.source(), path);
  EXPECT_EQ(back.module_names(), (std::vector<std::string>{"alice", "bob"}));
  EXPECT_EQ(back.optimizer_names(), std::vector<std::string>{"bob"});
  Net<T> alice2(11), bob2(12);
  Momentum<T> adam2(bob2.named_parameters(), 1.0);
  back.restore_module("alice", alice2);
  back.restore_module("bob", bob2);
  back.restore_optimizer("bob", adam2);
  expect_same_parameters<T>(alice, alice2);
  expect_same_parameters<T>(bob, bob2);
  expect_same_state<T>(adam, adam2);
  EXPECT_EQ(back.counter("episode"), 1234);
  EXPECT_EQ(back.counter("min"), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(back.counter("max"), std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(back.blob("bytes"), all_bytes());
  EXPECT_EQ(back.blob("empty"), "");
  EXPECT_EQ(back.meta("config"), kConfig);

  // The RNG continues where it was.
  std::mt19937_64 rng2;
  std::istringstream(back.blob("rng.env")) >> rng2;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(rng(), rng2());

  // Training continues identically from the restored state.
  train_steps(bob, adam, 2);
  train_steps(bob2, adam2, 2);
  expect_same_parameters<T>(bob, bob2);

  // Loading and saving again reproduces the file byte for byte.
  EXPECT_EQ(back.to_bytes(), read_bytes(path));
}

TEST(CheckpointRoundTrip, FloatIsBitExact) { round_trip<float>(); }
TEST(CheckpointRoundTrip, DoubleIsBitExact) { round_trip<double>(); }

TEST(CheckpointRoundTrip, MixedPrecisionModules) {
  Net<float> f(1);
  Net<double> d(2);
  Checkpoint ck;
  ck.add_module("f", f);
  ck.add_module("d", d);
  const Checkpoint back = Checkpoint::from_bytes(ck.to_bytes(), "mem");
  Net<float> f2(3);
  Net<double> d2(4);
  back.restore_module("f", f2);
  back.restore_module("d", d2);
  expect_same_parameters<float>(f, f2);
  expect_same_parameters<double>(d, d2);
}

TEST(CheckpointRoundTrip, RestoresWithoutSaving) {
  Net<double> a(1), b(2);
  Checkpoint ck;
  ck.add_module("a", a);
  // add_module copies: changing the module afterwards does not change the checkpoint.
  const auto before = a.parameter("weight").value();
  a.parameter("weight").value().setZero();
  ck.restore_module("a", b);
  EXPECT_TRUE(bit_equal(b.parameter("weight").value(), before));
}

// With the real optimizer and layers: train, checkpoint, restore into fresh
// objects, train on; both runs stay bit-identical.
TEST(CheckpointRoundTrip, AdamLinearAndLSTMContinueIdentically) {
  auto loss_of = [](nn::Linear& fc, nn::LSTMCell& cell, const autograd::Tensor& x) {
    const auto s = cell.forward(x);
    const auto y = fc.forward(s.h);
    return autograd::sum(autograd::mul(y, y));
  };
  std::mt19937_64 rng(5);
  nn::Linear fc(3, 2, rng), fc2(3, 2, rng);
  nn::LSTMCell cell(4, 3, rng), cell2(4, 3, rng);
  struct Model : nn::Module {
    Model(nn::Linear& a, nn::LSTMCell& b) {
      register_module("fc", a);
      register_module("memory", b);
    }
  } model(fc, cell), model2(fc2, cell2);
  nn::optim::Adam adam(model.named_parameters(), nn::optim::AdamOptions().lr(0.01));
  nn::optim::Adam adam2(model2.named_parameters(), nn::optim::AdamOptions().lr(0.5));
  const autograd::Tensor x = autograd::Tensor::constant(random_matrix<float>(5, 4, rng));
  auto train = [&](nn::Module& m, nn::optim::Adam& opt, nn::Linear& a, nn::LSTMCell& b, int n) {
    for (int k = 0; k < n; ++k) {
      m.zero_grad();
      loss_of(a, b, x).backward();
      opt.step();
    }
  };
  train(model, adam, fc, cell, 3);
  Checkpoint ck;
  ck.add_module("model", model);
  ck.add_optimizer("model", adam);
  TempDir dir;
  ck.save(dir.file("adam.safetensors"));
  const Checkpoint back = Checkpoint::load(dir.file("adam.safetensors"));
  back.restore_module("model", model2);
  back.restore_optimizer("model", adam2);
  EXPECT_EQ(adam2.lr(), 0.01);
  expect_same_parameters<float>(model, model2);
  train(model, adam, fc, cell, 2);
  train(model2, adam2, fc2, cell2, 2);
  expect_same_parameters<float>(model, model2);
}

// --- the layout -----------------------------------------------------------------------

TEST(CheckpointFormat, IsASafetensorsFileWithTheDocumentedKeys) {
  Net<float> net(1);
  Momentum<float> opt(net.named_parameters(), 0.5);
  Checkpoint ck;
  ck.add_module("bob", net);
  ck.add_optimizer("bob", opt);
  ck.set_counter("episode", -3);
  ck.set_blob("rng", std::string("\x01\xab", 2));
  ck.set_meta("config", "x");
  const Bytes bytes = ck.to_bytes();
  const std::string head(bytes.begin() + 8, bytes.begin() + 38);
  EXPECT_EQ(head, R"({"__metadata__":{"msp.crc32":")");
  const st::File f = st::parse(bytes, "ck");
  ASSERT_GE(f.metadata.size(), 3u);
  EXPECT_EQ(f.metadata[0].first, "msp.crc32");
  const std::map<std::string, std::string> md(f.metadata.begin(), f.metadata.end());
  EXPECT_EQ(md, (std::map<std::string, std::string>{{"msp.crc32", f.metadata[0].second},
                                                    {"msp.format", "msp-checkpoint"},
                                                    {"msp.version", "1"},
                                                    {"module.bob", "4"},
                                                    {"optimizer.bob", "8"},
                                                    {"lr.bob", "0.5"},
                                                    {"counter.episode", "-3"},
                                                    {"blob.rng", "01ab"},
                                                    {"meta.config", "x"}}));
  std::vector<std::pair<std::string, std::vector<std::uint64_t>>> shapes;
  for (const auto& [name, t] : f.tensors) shapes.emplace_back(name, t.shape());
  using S = std::vector<std::uint64_t>;
  EXPECT_EQ(shapes, (std::vector<std::pair<std::string, S>>{{"module/bob/weight", S{3, 2}},
                                                            {"module/bob/bias", S{3}},
                                                            {"module/bob/memory.weight_ih", S{4, 2}},
                                                            {"module/bob/memory.bias_ih", S{4}},
                                                            {"optim/bob/weight.momentum_buffer", S{3, 2}},
                                                            {"optim/bob/weight.step", S{1, 1}},
                                                            {"optim/bob/bias.momentum_buffer", S{1, 3}},
                                                            {"optim/bob/bias.step", S{1, 1}},
                                                            {"optim/bob/memory.weight_ih.momentum_buffer", S{4, 2}},
                                                            {"optim/bob/memory.weight_ih.step", S{1, 1}},
                                                            {"optim/bob/memory.bias_ih.momentum_buffer", S{1, 4}},
                                                            {"optim/bob/memory.bias_ih.step", S{1, 1}}}));
  // The stored CRC is the documented one.
  Bytes copy = bytes;
  fix_crc(copy);
  EXPECT_EQ(copy, bytes);
}

// --- corruption ----------------------------------------------------------------------

TEST(CheckpointCorruption, EveryTruncationIsAnError) {
  const Bytes good = small_checkpoint();
  ASSERT_NO_THROW(Checkpoint::from_bytes(good, "good"));
  for (std::size_t len = 0; len < good.size(); ++len) {
    const std::string msg = load_error(Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(len)));
    EXPECT_TRUE(contains(msg, "checkpoint 'ck.safetensors': not a valid safetensors file (truncated or corrupted?)"))
        << "length " << len;
  }
}

TEST(CheckpointCorruption, EverySingleByteChangeIsDetected) {
  const Bytes good = small_checkpoint();
  std::uint64_t header = 0;
  for (int k = 0; k < 8; ++k) header |= std::uint64_t{good[static_cast<std::size_t>(k)]} << (8 * k);
  const std::size_t data_start = 8 + header;
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (unsigned mask : {0x01u, 0x02u, 0x04u, 0x08u, 0x10u, 0x20u, 0x40u, 0x80u, 0xffu, 0x55u}) {
      Bytes b = good;
      b[i] ^= static_cast<unsigned char>(mask);
      const std::string msg = load_error(b);
      ASSERT_TRUE(contains(msg, "checkpoint 'ck.safetensors': ")) << "byte " << i << " mask " << mask;
      // Tensor data has no structure to break: only the CRC can catch it.
      if (i >= data_start) {
        ASSERT_TRUE(contains(msg, "checksum mismatch")) << "byte " << i << " mask " << mask;
      }
    }
  }
}

TEST(CheckpointCorruption, RandomMultiByteDamageIsDetected) {
  const Bytes good = small_checkpoint();
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<std::size_t> pos(0, good.size() - 1);
  std::uniform_int_distribution<int> byte(1, 255);
  for (int trial = 0; trial < 3000; ++trial) {
    Bytes b = good;
    for (int k = 0; k < 2 + trial % 7; ++k) b[pos(rng)] ^= static_cast<unsigned char>(byte(rng));
    if (b == good) continue;
    EXPECT_NE(load_error(b), "(no error)") << "trial " << trial;
  }
}

TEST(CheckpointCorruption, ChecksumMismatchMessage) {
  Bytes b = small_checkpoint();
  b.back() ^= 0x01;  // a bit of the last tensor's data
  const std::string msg = load_error(b);
  EXPECT_TRUE(contains(msg, "checkpoint 'ck.safetensors': checksum mismatch: msp.crc32 is "));
  EXPECT_TRUE(contains(msg, "; the file is corrupted"));
  b = small_checkpoint();
  b[38] = 'X';
  EXPECT_TRUE(contains(load_error(b), "msp.crc32 'X"));
}

// --- mismatches -------------------------------------------------------------------------

std::string restore_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CheckpointMismatch, ModuleErrorsNameTheFileAndTensor) {
  TempDir dir;
  const std::string path = dir.file("ck.safetensors");
  Net<float> bob(1);
  Checkpoint ck;
  ck.add_module("bob", bob);
  ck.add_module("alice", bob);
  ck.save(path);
  const Checkpoint back = Checkpoint::load(path);
  const std::string prefix = "checkpoint '" + path + "': ";

  Net<float> wide(2, 5);
  const auto wide_before = wide.parameter("weight").value();
  EXPECT_TRUE(contains(restore_error([&] { back.restore_module("bob", wide); }),
                       prefix + "module 'bob': tensor 'weight' has shape [3, 2] but the parameter is [5 x 2]"));
  EXPECT_TRUE(bit_equal(wide.parameter("weight").value(), wide_before));  // untouched

  Net<float> any(3);
  EXPECT_TRUE(contains(restore_error([&] { back.restore_module("carol", any); }),
                       prefix + "no module named 'carol' (modules: alice, bob)"));

  Net<double> dbl(4);
  EXPECT_TRUE(contains(restore_error([&] { back.restore_module("bob", dbl); }),
                       prefix + "module 'bob': tensor 'weight' is F32 but the module holds F64"));

  struct Other : nn::Module {
    Other() {
      register_parameter("weight", autograd::Tensor::leaf(autograd::Matrix<float>::Zero(3, 2)));
      register_parameter("gain", autograd::Tensor::leaf(autograd::Matrix<float>::Zero(1, 3)));
    }
  } other;
  const std::string names = restore_error([&] { back.restore_module("bob", other); });
  EXPECT_TRUE(contains(names, prefix + "module 'bob': tensor names do not match the module's parameters"));
  EXPECT_TRUE(contains(names, "missing: gain; unexpected: bias, memory.weight_ih, memory.bias_ih"));
}

TEST(CheckpointMismatch, OptimizerErrorsNameTheFile) {
  Net<float> net(1);
  Momentum<float> opt(net.named_parameters(), 0.1);
  Checkpoint ck;
  ck.add_optimizer("opt", opt);
  const Checkpoint back = Checkpoint::from_bytes(ck.to_bytes(), "o.safetensors");

  Net<float> wide(2, 5);
  Momentum<float> wide_opt(wide.named_parameters(), 0.2);
  EXPECT_TRUE(contains(restore_error([&] { back.restore_optimizer("opt", wide_opt); }),
                       "checkpoint 'o.safetensors': optimizer 'opt': Momentum::load_state: entry "
                       "'weight.momentum_buffer' has the wrong shape"));
  EXPECT_EQ(wide_opt.lr(), 0.2);  // lr is restored only after the state loaded

  Net<double> dbl(3);
  Momentum<double> dbl_opt(dbl.named_parameters(), 0.2);
  EXPECT_TRUE(contains(restore_error([&] { back.restore_optimizer("opt", dbl_opt); }),
                       "optimizer 'opt': state 'weight.momentum_buffer' is F32 but the optimizer holds F64"));
  EXPECT_TRUE(contains(restore_error([&] { back.restore_optimizer("adam", wide_opt); }),
                       "no optimizer named 'adam' (optimizers: opt)"));
}

TEST(CheckpointMismatch, MissingEntries) {
  const Checkpoint ck = Checkpoint::from_bytes(small_checkpoint(), "s");
  EXPECT_TRUE(contains(restore_error([&] { ck.counter("step"); }), "no counter named 'step' (counters: episode)"));
  EXPECT_TRUE(contains(restore_error([&] { ck.blob("x"); }), "no blob named 'x' (blobs: rng)"));
  EXPECT_TRUE(contains(restore_error([&] { ck.meta("x"); }), "no meta entry named 'x' (meta: config)"));
  EXPECT_TRUE(ck.has_counter("episode"));
  EXPECT_FALSE(ck.has_counter("step"));
}

TEST(CheckpointMismatch, VersionAndFormat) {
  Bytes b = small_checkpoint();
  const std::string text(b.begin(), b.end());
  const auto at = text.find(R"("msp.version":"1")");
  ASSERT_NE(at, std::string::npos);
  b[at + 15] = '2';
  fix_crc(b);  // as a future writer would
  EXPECT_TRUE(contains(load_error(b), "format version '2' is not supported (this build reads version 1)"));

  EXPECT_TRUE(contains(load_error(crafted({{"msp.format", "other"}, {"msp.version", "1"}})), "not an msp checkpoint"));
  // A plain weights file is not a checkpoint.
  Net<float> net(1);
  EXPECT_TRUE(contains(load_error(st::serialize(st::module_tensors(net))), "not an msp checkpoint"));
  EXPECT_TRUE(contains(load_error(st::serialize({}, {{"msp.format", "msp-checkpoint"}, {"msp.crc32", "0"}})),
                       "msp.crc32 is not the first __metadata__ entry"));
  EXPECT_TRUE(contains(load_error(st::serialize({}, {{"msp.format", "msp-checkpoint"}, {"msp.version", "9"}})),
                       "format version '9' is not supported"));
}

// Checks after the CRC: files a buggy or hostile writer could make.
TEST(CheckpointMismatch, MalformedContentWithAValidChecksum) {
  const st::Tensor one = st::Tensor::scalar(1.0f);
  EXPECT_EQ(load_error(crafted(kHead)), "(no error)");
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"weird", "1"}}))), "__metadata__ 'weird': unknown key"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"colour.x", "1"}}))), "'colour.x': unknown key"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"counter.", "1"}}))), "'counter.': empty name"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"counter.c", "12x"}}))), "is not a 64-bit integer"));
  EXPECT_TRUE(
      contains(load_error(crafted(head_plus({{"counter.c", "9223372036854775808"}}))), "is not a 64-bit integer"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"blob.b", "abc"}}))), "value is not lower-case hex"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"blob.b", "AB"}}))), "value is not lower-case hex"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"module.m", "-1"}}))), "is not a tensor count"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"module.a/b", "0"}}))), "the name contains '/'"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"optimizer.o", "0"}}))), "optimizer 'o' has no lr.o entry"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"lr.o", "0.1"}}))), "lr.o has no optimizer.o entry"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"optimizer.o", "0"}, {"lr.o", "fast"}}))), "is not a number"));
  EXPECT_TRUE(
      contains(load_error(crafted(head_plus({{"module.m", "1"}}), {{"stray", one}})), "unexpected tensor 'stray'"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"module.m", "1"}}), {{"module/m/", one}})),
                       "unexpected tensor 'module/m/'"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"module.m", "1"}}), {{"module/n/w", one}})),
                       "tensor 'module/n/w' belongs to no module in __metadata__"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"module.m", "2"}}), {{"module/m/w", one}})),
                       "module 'm' should have 2 tensors but the file holds 1"));
  EXPECT_TRUE(contains(load_error(crafted(head_plus({{"optimizer.o", "0"}, {"lr.o", "1"}}), {{"optim/o/s", one}})),
                       "optimizer 'o' should have 0 tensors but the file holds 1"));
  // An empty module is kept.
  const Checkpoint ck = Checkpoint::from_bytes(crafted(head_plus({{"module.m", "0"}})), "x");
  EXPECT_TRUE(ck.has_module("m"));
}

TEST(CheckpointApi, NameRules) {
  Net<float> net(1);
  Checkpoint ck;
  ck.add_module("bob", net);
  EXPECT_TRUE(contains(restore_error([&] { ck.add_module("bob", net); }), "a module named 'bob' was already added"));
  EXPECT_TRUE(contains(restore_error([&] { ck.add_module("a/b", net); }), "contains '/'"));
  EXPECT_THROW(ck.add_module("", net), CheckpointError);
  EXPECT_THROW(ck.set_counter("", 1), CheckpointError);
  EXPECT_THROW(ck.set_blob("", ""), CheckpointError);
  EXPECT_THROW(ck.set_meta("", ""), CheckpointError);
  ck.set_counter("c", 1);
  ck.set_counter("c", 2);  // setters replace
  EXPECT_EQ(ck.counter("c"), 2);
  ck.set_meta("bad", "\xff");
  EXPECT_TRUE(
      contains(restore_error([&] { ck.to_bytes(); }), "the value of __metadata__ key 'meta.bad' is not valid UTF-8"));
}

// --- files ---------------------------------------------------------------------------

TEST(CheckpointFiles, LoadErrorsNameThePath) {
  TempDir dir;
  EXPECT_TRUE(contains(restore_error([&] { Checkpoint::load(dir.file("none.safetensors")); }),
                       "none.safetensors': cannot open"));
  const Bytes good = small_checkpoint();
  write_bytes(dir.file("cut.safetensors"), Bytes(good.begin(), good.begin() + 100));
  EXPECT_TRUE(contains(restore_error([&] { Checkpoint::load(dir.file("cut.safetensors")); }),
                       "checkpoint '" + dir.file("cut.safetensors") + "': not a valid safetensors file"));
}

TEST(CheckpointFiles, FailedSaveLeavesTheOldCheckpoint) {
  TempDir dir;
  const std::string path = dir.file("ck.safetensors");
  Net<float> small(1);
  Checkpoint old_ck;
  old_ck.add_module("m", small);
  old_ck.set_counter("step", 1);
  old_ck.save(path);
  const Bytes old_bytes = read_bytes(path);

  Checkpoint big;
  big.set_blob("payload", std::string(100000, 'x'));
  big.set_counter("step", 2);
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  auto* old_handler = ::signal(SIGXFSZ, SIG_IGN);
  rlimit limited = saved;
  limited.rlim_cur = 8192;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &limited), 0);
  const std::string msg = restore_error([&] { big.save(path); });
  ::setrlimit(RLIMIT_FSIZE, &saved);
  ::signal(SIGXFSZ, old_handler);

  EXPECT_TRUE(contains(msg, "checkpoint '" + path + "': save failed: "));
  EXPECT_TRUE(contains(msg, "write failed (8192 of"));
  EXPECT_EQ(read_bytes(path), old_bytes);
  EXPECT_EQ(Checkpoint::load(path).counter("step"), 1);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir.path())) names.push_back(e.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{"ck.safetensors"});
}

// --- newest valid checkpoint ------------------------------------------------------------

TEST(CheckpointLatest, NaturalOrder) {
  EXPECT_TRUE(nn::natural_less("ckpt-9", "ckpt-10"));
  EXPECT_FALSE(nn::natural_less("ckpt-10", "ckpt-9"));
  EXPECT_TRUE(nn::natural_less("ckpt-000009", "ckpt-10"));
  EXPECT_TRUE(nn::natural_less("a", "b"));
  EXPECT_TRUE(nn::natural_less("ck", "ck-1"));
  EXPECT_FALSE(nn::natural_less("ck-1", "ck"));
  EXPECT_TRUE(nn::natural_less("ck-01", "ck-1"));  // numerically equal: plain order decides
  EXPECT_FALSE(nn::natural_less("ck-1", "ck-01"));
  EXPECT_FALSE(nn::natural_less("x", "x"));
  EXPECT_TRUE(nn::natural_less("run2-step100", "run10-step1"));
}

TEST(CheckpointLatest, SkipsInvalidAndPicksTheNewestGood) {
  TempDir dir;
  auto save_step = [&](int step) {
    Net<float> net(static_cast<std::uint64_t>(step));
    Checkpoint ck;
    ck.add_module("net", net);
    ck.set_counter("step", step);
    const std::string path = dir.file("ckpt-" + std::to_string(step) + ".safetensors");
    ck.save(path);
    return path;
  };
  save_step(9);
  save_step(10);
  const std::string cut = save_step(11);
  Bytes b = read_bytes(cut);
  b.resize(b.size() / 2);  // a power cut while writing in place (what rename prevents)
  write_bytes(cut, b);
  const std::string flipped = save_step(100);
  b = read_bytes(flipped);
  b[b.size() - 3] ^= 0x10;
  write_bytes(flipped, b);
  save_step(200);
  fs::rename(dir.file("ckpt-200.safetensors"), dir.file(".ckpt-200.safetensors.tmp.1.0"));  // hidden: ignored
  fs::create_directory(dir.file("ckpt-300.safetensors"));                                   // not a file: ignored
  write_bytes(dir.file("notes.txt"), {'h', 'i'});                                           // other suffix

  const nn::LatestCheckpoint latest = nn::find_latest_checkpoint(dir.path().string());
  ASSERT_TRUE(latest.checkpoint.has_value());
  EXPECT_EQ(latest.checkpoint->counter("step"), 10);
  EXPECT_EQ(latest.checkpoint->source(), dir.file("ckpt-10.safetensors"));
  ASSERT_EQ(latest.skipped.size(), 2u);
  EXPECT_EQ(latest.skipped[0].path, flipped);
  EXPECT_TRUE(contains(latest.skipped[0].reason, "checksum mismatch"));
  EXPECT_EQ(latest.skipped[1].path, cut);
  EXPECT_TRUE(contains(latest.skipped[1].reason, "not a valid safetensors file (truncated or corrupted?)"));

  // A different suffix selects other files.
  EXPECT_FALSE(nn::find_latest_checkpoint(dir.path().string(), ".ckpt").checkpoint.has_value());
}

TEST(CheckpointLatest, EmptyAndMissingFolders) {
  TempDir dir;
  const nn::LatestCheckpoint none = nn::find_latest_checkpoint(dir.path().string());
  EXPECT_FALSE(none.checkpoint.has_value());
  EXPECT_TRUE(none.skipped.empty());
  EXPECT_TRUE(contains(restore_error([&] { nn::find_latest_checkpoint(dir.file("absent")); }),
                       "find_latest_checkpoint: cannot list '" + dir.file("absent") + "'"));
}

}  // namespace
