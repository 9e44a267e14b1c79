// A user-written autograd op and its gradient check.
//
// my_softplus(x) = log(1 + exp(x)), computed stably as max(x, 0) + log1p(exp(-|x|)),
// with derivative sigmoid(x). An op is one function: compute the value,
// record the backward formula beside it (make_result; see docs/adding-an-op.md
// in the msp sources). gradcheck compares the Jacobian from backward with
// central differences; it must pass for my_softplus, alone and inside a
// composite, and must catch the same op with a wrong derivative. msp has its
// own autograd::softplus since 0.2; the user's op must agree with it.
// Exits 0 on success, 1 on failure.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "autograd/autograd.h"

namespace {

using autograd::BackwardContext;
using autograd::BasicTensor;
using autograd::Matrix;

/// softplus(a) elementwise. d/da = g * sigmoid(a). With `wrong`, the
/// backward forgets the sigmoid (d/da = g), for gradcheck to catch.
template <typename T>
BasicTensor<T> my_softplus(const BasicTensor<T>& a, bool wrong = false) {
  Matrix<T> v = a.value().unaryExpr([](T x) { return std::max(x, T(0)) + std::log1p(std::exp(-std::abs(x))); });
  return BasicTensor<T>::make_result(
      "my_softplus", std::move(v), {&a}, [wrong](const Matrix<T>& g, BackwardContext<T>& ctx) {
        if (!ctx.wants(0)) return;
        if (wrong) {
          ctx.accumulate(0, g);
          return;
        }
        const Matrix<T> s = ctx.in(0).unaryExpr([](T x) { return T(1) / (T(1) + std::exp(-x)); });
        ctx.accumulate(0, Matrix<T>(g.cwiseProduct(s)));
      });
}

}  // namespace

int main() {
  using autograd::TensorD;
  using Fn = std::vector<TensorD>;
  Matrix<double> x(3, 4), w(4, 2);
  x << -3.0, -0.5, 0.25, 2.0, 1.5, -1.25, 0.75, -2.5, 0.1, 3.5, -0.2, 0.6;
  w << 0.3, -0.7, 1.1, 0.4, -0.9, 0.2, 0.5, -0.6;
  const std::vector<TensorD> inputs{TensorD::leaf(x, true), TensorD::leaf(w, true)};

  int failures = 0;
  const auto check = [&](const char* what, bool expect_ok, const autograd::GradcheckResult& r) {
    const bool as_expected = r.ok == expect_ok;
    std::printf("custom_op_gradcheck: %s: %s\n  %s\n", what, as_expected ? "as expected" : "UNEXPECTED",
                r.report.c_str());
    if (!as_expected) ++failures;
  };

  check("my_softplus", true, autograd::gradcheck([](const Fn& in) { return my_softplus(in[0]); }, inputs));
  check("sum(my_softplus(x W) * x W)", true,
        autograd::gradcheck(
            [](const Fn& in) {
              const TensorD h = autograd::matmul(in[0], in[1]);
              return autograd::sum(my_softplus(h) * h);
            },
            inputs));
  check("my_softplus with a wrong derivative", false,
        autograd::gradcheck([](const Fn& in) { return my_softplus(in[0], /*wrong=*/true); }, inputs));

  // The float instantiation of the same op agrees with double to float precision.
  const autograd::Tensor xf = autograd::Tensor::constant(x.cast<float>());
  const double diff =
      (my_softplus(xf).value().cast<double>() - my_softplus(TensorD::constant(x)).value()).cwiseAbs().maxCoeff();
  std::printf("custom_op_gradcheck: float vs double max |difference| %.3g\n", diff);
  if (!(diff < 1e-6)) ++failures;
  // ... and with msp's own softplus.
  const TensorD xd = TensorD::constant(x);
  const double vs_msp = (my_softplus(xd).value() - autograd::softplus(xd).value()).cwiseAbs().maxCoeff();
  std::printf("custom_op_gradcheck: against autograd::softplus max |difference| %.3g\n", vs_msp);
  if (!(vs_msp < 1e-12)) ++failures;

  if (failures > 0) {
    std::printf("custom_op_gradcheck: FAILED (%d)\n", failures);
    return 1;
  }
  std::printf("custom_op_gradcheck: ok\n");
  return 0;
}
