// clone() and to<float>() / to<double>() of user-defined modules through
// nn::Cloneable (nn/module.h, Note [cloneable user modules]): what a user
// module must provide, and that the copies are deep, exact and independent.
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "autograd/ops.h"
#include "nn/nn.h"

namespace {

using MatD = autograd::Matrix<double>;
using TensorD = autograd::TensorD;

// A user module as docs/nn.md shows it: a template of its scalar type, two
// Linear members, a Dropout member, and options() giving its constructor's
// arguments as a tuple. The constructor initialises from its own seed; a
// copy's values are the original's anyway.
template <typename T>
struct CloneMlp : nn::Cloneable<CloneMlp, T> {
  using Tensor = autograd::BasicTensor<T>;
  nn::BasicLinear<T> fc1, fc2;
  nn::BasicDropout<T> drop;
  int in, hidden;
  std::uint64_t seed;

  CloneMlp(int in_features, int hidden_features, std::uint64_t init_seed)
      : CloneMlp(in_features, hidden_features, init_seed, std::mt19937_64(init_seed)) {}
  Tensor forward(const Tensor& x) { return fc2.forward(drop.forward(autograd::tanh(fc1.forward(x)))); }
  auto options() const { return std::tuple(in, hidden, seed); }

 private:
  CloneMlp(int in_features, int hidden_features, std::uint64_t init_seed, std::mt19937_64 rng)
      : fc1(in_features, hidden_features, rng),
        fc2(hidden_features, 1, rng),
        drop(0.5, rng),
        in(in_features),
        hidden(hidden_features),
        seed(init_seed) {
    this->register_module("fc1", fc1);
    this->register_module("fc2", fc2);
    this->register_module("drop", drop);
  }
};

// The least a user module can provide: nothing but the base, with a default
// constructor (no options()); a parameter, a buffer and a ModuleList child.
template <typename T>
struct CloneScale : nn::Cloneable<CloneScale, T> {
  using Mat = autograd::Matrix<T>;
  nn::BasicModuleList<T> parts;
  CloneScale() {
    this->register_parameter("w", autograd::BasicTensor<T>::leaf(Mat::Constant(1, 3, T(2))));
    this->register_buffer("count", autograd::BasicTensor<T>::leaf(Mat::Zero(1, 1)));
    this->register_module("parts", parts);
    parts.template emplace_back<nn::BasicLinear<T>>(3, 3);
  }
};

// An options struct instead of a tuple.
struct CloneHeadOptions {
  int width = 2;
};
template <typename T>
struct CloneHead : nn::Cloneable<CloneHead, T> {
  CloneHeadOptions opts;
  nn::BasicLinear<T> out;
  explicit CloneHead(const CloneHeadOptions& o) : opts(o), out(o.width, 1) { this->register_module("out", out); }
  const CloneHeadOptions& options() const { return opts; }
};

template <typename T, typename U>
void expect_same_state_new_tensors(const nn::BasicModule<T>& a, const nn::BasicModule<U>& b) {
  const auto sa = a.state_dict();
  const auto sb = b.state_dict();
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sa[i].first, sb[i].first);
    EXPECT_EQ(sa[i].second.value().template cast<U>(), sb[i].second.value()) << sa[i].first;
    EXPECT_NE(static_cast<const void*>(sa[i].second.impl().get()), static_cast<const void*>(sb[i].second.impl().get()))
        << sa[i].first << " is shared";
  }
}

TEST(UserModuleClone, CloneIsADeepExactCopyThatDrawsTheSameMasks) {
  CloneMlp<double> net(3, 5, 7);
  // Values the constructor would not give, so the copy must take them.
  net.fc1.weight().value().setConstant(0.25);
  net.named_buffers();  // none: only parameters
  const TensorD x = TensorD::constant(MatD::Constant(4, 3, 0.5));
  net.forward(x);  // advances the Dropout's engine
  const std::unique_ptr<nn::ModuleD> copy = net.clone();
  auto& twin = dynamic_cast<CloneMlp<double>&>(*copy);
  expect_same_state_new_tensors(net, twin);
  // Training mode, Dropout engines continued: the same output, mask included.
  EXPECT_TRUE(twin.is_training());
  EXPECT_EQ(twin.forward(x).value(), net.forward(x).value());
  // Independent: changing the copy leaves the original alone.
  twin.fc1.weight().value().setZero();
  EXPECT_EQ(net.fc1.weight().value(), MatD::Constant(5, 3, 0.25));
}

TEST(UserModuleClone, EachSubmoduleKeepsItsOwnMode) {
  CloneMlp<double> net(2, 3, 1);
  net.drop.eval();  // the root stays in training mode
  const std::unique_ptr<nn::ModuleD> copy = net.clone();
  auto& twin = dynamic_cast<CloneMlp<double>&>(*copy);
  EXPECT_TRUE(twin.is_training());
  EXPECT_TRUE(twin.fc1.is_training());
  EXPECT_FALSE(twin.drop.is_training());
  // The built-in containers too: a child in eval mode in a list in training mode.
  nn::ModuleListD list;
  list.emplace_back<nn::LinearD>(2, 2);
  list.emplace_back<nn::DropoutD>(0.5, std::uint64_t{2});
  list[1].eval();
  const std::unique_ptr<nn::Module> f = list.to<float>();
  auto& list_f = dynamic_cast<nn::ModuleList&>(*f);
  EXPECT_TRUE(list_f.is_training());
  EXPECT_TRUE(list_f[0].is_training());
  EXPECT_FALSE(list_f[1].is_training());
}

TEST(UserModuleClone, ToFloatAndBack) {
  CloneMlp<double> net(3, 4, 9);
  net.eval();
  const std::unique_ptr<nn::Module> f = net.to<float>();
  auto& nf = dynamic_cast<CloneMlp<float>&>(*f);
  expect_same_state_new_tensors(net, nf);
  EXPECT_FALSE(nf.is_training());
  const TensorD x = TensorD::constant(MatD::Constant(2, 3, -0.3));
  const MatD yf = nf.forward(x.to<float>()).value().cast<double>();
  EXPECT_LT((yf - net.forward(x).value()).cwiseAbs().maxCoeff(), 1e-6);
  const std::unique_ptr<nn::ModuleD> back = nf.to<double>();
  EXPECT_EQ(dynamic_cast<CloneMlp<double>&>(*back).fc2.weight().value(),
            net.fc2.weight().value().cast<float>().cast<double>());
}

TEST(UserModuleClone, DefaultConstructedModuleWithBufferAndContainer) {
  CloneScale<double> s;
  s.parameter("w").value()(0, 1) = -1.5;
  s.buffer("count").value()(0, 0) = 42;
  s.parts.at<nn::LinearD>(0).bias().value().setConstant(0.125);
  const std::unique_ptr<nn::ModuleD> copy = s.clone();
  EXPECT_NE(dynamic_cast<CloneScale<double>*>(copy.get()), nullptr);
  expect_same_state_new_tensors(s, *copy);
  EXPECT_EQ(copy->buffer("count").value()(0, 0), 42);
  const std::unique_ptr<nn::Module> f = s.to<float>();
  expect_same_state_new_tensors(s, *f);
}

TEST(UserModuleClone, OptionsStructAndContainersOfUserModules) {
  CloneHead<double> head(CloneHeadOptions{4});
  head.out.weight().value().setConstant(3.0);
  const std::unique_ptr<nn::ModuleD> h2 = head.clone();
  EXPECT_EQ(dynamic_cast<CloneHead<double>&>(*h2).opts.width, 4);
  expect_same_state_new_tensors(head, *h2);
  // In a Sequential (re-typed as the same template) and a ModuleList.
  nn::SequentialD seq;
  seq.emplace_back<nn::LinearD>(2, 3);
  seq.emplace_back<CloneMlp<double>>(3, 2, 5);
  seq.at<CloneMlp<double>>(1).eval();
  const TensorD x = TensorD::constant(MatD::Constant(3, 2, 0.75));
  const std::unique_ptr<nn::Module> sf = seq.to<float>();
  auto& seq_f = dynamic_cast<nn::Sequential&>(*sf);
  EXPECT_NE(dynamic_cast<CloneMlp<float>*>(&seq_f[1]), nullptr);
  EXPECT_LT((seq_f.forward(x.to<float>()).value().cast<double>() - seq.forward(x).value()).cwiseAbs().maxCoeff(), 1e-6);
  nn::ModuleListD list;
  list.emplace_back<CloneHead<double>>(CloneHeadOptions{2});
  list.emplace_back<CloneScale<double>>();
  const std::unique_ptr<nn::ModuleD> l2 = list.clone();
  expect_same_state_new_tensors(list, *l2);
}

// options() out of date: the copy's constructor builds another structure,
// and the error says where.
template <typename T>
struct CloneStale : nn::Cloneable<CloneStale, T> {
  nn::BasicModuleList<T> layers;
  int depth;
  explicit CloneStale(int d) : depth(d) {
    this->register_module("layers", layers);
    for (int i = 0; i < d; ++i) layers.template emplace_back<nn::BasicLinear<T>>(2, 2);
  }
  int options() const { return 1; }  // forgets depth
};

TEST(UserModuleClone, AStaleOptionsIsRefusedByName) {
  CloneStale<double> net(3);
  try {
    static_cast<void>(net.clone());
    FAIL() << "a copy of another structure was accepted";
  } catch (const nn::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'layers'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("options()"), std::string::npos) << e.what();
  }
  // A module that is not Cloneable still says what to do.
  struct Plain : nn::ModuleD {};
  Plain plain;
  try {
    static_cast<void>(plain.clone());
    FAIL() << "no error";
  } catch (const nn::Error& e) {
    EXPECT_NE(std::string(e.what()).find("nn::Cloneable"), std::string::npos) << e.what();
  }
}

TEST(UserModuleClone, DropoutExtraStateRoundTripsAndRefusesGarbage) {
  nn::DropoutD a(0.5, std::uint64_t{3});
  nn::DropoutD b(0.5, std::uint64_t{4});
  const TensorD ones = TensorD::constant(MatD::Ones(5, 5));
  a.forward(ones);
  b.set_extra_state(a.get_extra_state());
  EXPECT_EQ(b.forward(ones).value(), a.forward(ones).value());
  EXPECT_THROW(b.set_extra_state("not an engine"), nn::Error);
  nn::LinearD lin(2, 2);
  EXPECT_EQ(lin.get_extra_state(), "");
  EXPECT_THROW(lin.set_extra_state("x"), nn::Error);
}

}  // namespace
