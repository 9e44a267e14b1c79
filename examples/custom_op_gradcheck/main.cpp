// A user-written autograd op and its gradient check.
//
// my_softplus(x) = log(1 + exp(x)), computed stably as max(x, 0) + log1p(exp(-|x|)),
// with derivative sigmoid(x). An op is one function: compute the value,
// record the backward formula beside it (make_result; see docs/adding-an-op.md
// in the msp sources). gradcheck compares the Jacobian from backward with
// central differences; it must pass for my_softplus, alone and inside a
// composite, and must catch the same op with a wrong derivative. msp has its
// own autograd::softplus since 0.2; the user's op must agree with it.
// A second, binary op, my_hypot(a, b) = sqrt(a^2 + b^2), broadcasts its
// operands as msp's own binary ops do, through autograd/custom_op.h, and
// gradcheck names its inputs by the names given to it.
// Exits 0 on success, 1 on failure.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "autograd/autograd.h"
#include "autograd/custom_op.h"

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

/// sqrt(a^2 + b^2) elementwise, a and b broadcast (e.g. [B x N] and [1 x N]).
/// d/da = g a / y, d/db = g b / y; accumulate sums each back to its input's shape.
template <typename T>
BasicTensor<T> my_hypot(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  const autograd::Shape s = autograd::broadcast_shape("my_hypot", autograd::shape_of(a), autograd::shape_of(b));
  const Matrix<T> x = autograd::expand(a.value(), s), y = autograd::expand(b.value(), s);
  Matrix<T> v = (x.array().square() + y.array().square()).sqrt().matrix();
  return BasicTensor<T>::make_result("my_hypot", std::move(v), {&a, &b},
                                     [s](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       const Matrix<T>& out = ctx.out();
                                       for (std::size_t k = 0; k < 2; ++k) {
                                         if (!ctx.wants(k)) continue;
                                         const Matrix<T> xk = autograd::expand(ctx.in(k), s);
                                         ctx.accumulate(k, Matrix<T>(g.cwiseProduct(xk).cwiseQuotient(out)));
                                       }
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

  // The binary op broadcasts [3 x 4] with [1 x 4]; gradcheck names the inputs.
  Matrix<double> row(1, 4);
  row << 0.5, -1.5, 2.0, 0.8;
  const std::vector<TensorD> pair{TensorD::leaf(x, true), TensorD::leaf(row, true)};
  const auto named = autograd::GradcheckOptions().set_names({"x", "row"});
  check("my_hypot(x, row), broadcast", true,
        autograd::gradcheck([](const Fn& in) { return my_hypot(in[0], in[1]); }, pair, named));
  const auto wrong_row = autograd::gradcheck(
      [](const Fn& in) { return my_hypot(in[0], autograd::TensorD::constant(in[1].value())) + in[1]; }, pair, named);
  check("my_hypot with the row's own gradient dropped", false, wrong_row);
  if (wrong_row.report.find("worst: input 'row'") == std::string::npos) {
    std::printf("custom_op_gradcheck: the report does not name input 'row'\n");
    ++failures;
  }
  try {
    (void)my_hypot(TensorD::constant(x), TensorD::constant(Matrix<double>::Ones(2, 4)));
    std::printf("custom_op_gradcheck: my_hypot accepted [3 x 4] with [2 x 4]\n");
    ++failures;
  } catch (const autograd::ShapeError& e) {
    std::printf("custom_op_gradcheck: %s\n", e.what());
  }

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
