// The activation modules (nn/activation.h): each module's forward is its
// autograd op with the module's options, checked against PyTorch 1.13 (the
// `activations` case of test/data/reference/torch_golden.json) through the
// module, with a gradient check through a Sequential of them.

#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "golden.h"
#include "nn/nn.h"

namespace {

using nn_test::golden_case;
using nn_test::golden_tol;
using nn_test::json;
using nn_test::mat;
using nn_test::near;

template <typename T>
class ActivationGolden : public ::testing::Test {};
using Precisions = ::testing::Types<float, double>;
TYPED_TEST_SUITE(ActivationGolden, Precisions);

TYPED_TEST(ActivationGolden, ModulesMatchTorch) {
  using T = TypeParam;
  using Tensor = autograd::BasicTensor<T>;
  const json& c = golden_case("activations");
  nn::BasicSigmoid<T> sigmoid;
  nn::BasicSoftplus<T> softplus;
  nn::BasicSoftplus<T> softplus2(2.0, 5.0);
  nn::BasicGELU<T> gelu;
  nn::BasicGELU<T> gelu_tanh("tanh");
  nn::BasicLeakyReLU<T> leaky;
  nn::BasicLeakyReLU<T> leaky2(0.2);
  nn::BasicELU<T> elu;
  nn::BasicELU<T> elu2(0.5);
  const std::vector<std::pair<std::string, std::function<Tensor(const Tensor&)>>> forwards{
      {"sigmoid", [&](const Tensor& x) { return sigmoid.forward(x); }},
      {"softplus", [&](const Tensor& x) { return softplus.forward(x); }},
      {"softplus_beta2_threshold5", [&](const Tensor& x) { return softplus2.forward(x); }},
      {"gelu", [&](const Tensor& x) { return gelu.forward(x); }},
      {"gelu_tanh", [&](const Tensor& x) { return gelu_tanh.forward(x); }},
      {"leaky_relu", [&](const Tensor& x) { return leaky.forward(x); }},
      {"leaky_relu_0.2", [&](const Tensor& x) { return leaky2.forward(x); }},
      {"elu", [&](const Tensor& x) { return elu.forward(x); }},
      {"elu_alpha0.5", [&](const Tensor& x) { return elu2.forward(x); }},
  };
  for (const auto& [name, forward] : forwards) {
    SCOPED_TRACE(name);
    const json& r = c.at("results").at(name);
    Tensor x = Tensor::leaf(mat<T>(c.at(r.at("input").get<std::string>())), true);
    Tensor y = forward(x);
    EXPECT_TRUE(near(y.value(), mat<double>(r.at("y")), golden_tol<T>()));
    y.backward(mat<T>(c.at("upstream")));
    EXPECT_TRUE(near(x.grad(), mat<double>(r.at("grad_x")), golden_tol<T>()));
  }
}

TEST(ActivationModules, InASequentialWithGradcheck) {
  std::mt19937_64 rng(5);
  nn::SequentialD net;
  auto& l1 = net.emplace_back<nn::LinearD>(3, 4, rng);
  net.emplace_back<nn::GELUD>("tanh");
  auto& l2 = net.emplace_back<nn::LinearD>(4, 4, rng);
  net.emplace_back<nn::ELUD>(0.7);
  net.emplace_back<nn::SoftplusD>();
  net.emplace_back<nn::SigmoidD>();
  net.emplace_back<nn::LeakyReLUD>(0.1);
  EXPECT_EQ(net.named_parameters().size(), 4u);  // activations have none
  autograd::Matrix<double> x(5, 3);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = 2.0 * nn::init::uniform01(rng) - 1.0;
  auto fn = [&](const std::vector<autograd::TensorD>& in) {
    l1.parameter("weight") = in[0];
    l2.parameter("weight") = in[1];
    return net.forward(autograd::TensorD::constant(x));
  };
  const auto r = autograd::gradcheck(
      fn, {autograd::TensorD::leaf(l1.weight().value(), true), autograd::TensorD::leaf(l2.weight().value(), true)});
  EXPECT_TRUE(r) << r.report;
  EXPECT_THROW(nn::GELU("erf"), nn::Error);
  EXPECT_THROW(nn::Softplus(0.0), nn::Error);
  EXPECT_THROW(nn::ELU().forward(autograd::Tensor()), nn::Error);
}

}  // namespace
