// The tape itself: accumulation, upstream gradients, released graphs,
// detach, NoGradGuard, requires_grad propagation, deep and wide graphs,
// error messages, and float/double agreement.

#include <gtest/gtest.h>

#include <pthread.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "autograd_test_util.h"

namespace {

using namespace agt;
namespace ag = autograd;

/// Whether `what` starts with `prefix`.
bool starts_with(const std::string& what, const std::string& prefix) { return what.rfind(prefix, 0) == 0; }

/// The message of the exception of type E that `fn` throws; fails otherwise.
template <typename E>
std::string message_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw the wrong type: " << e.what();
    return {};
  }
  ADD_FAILURE() << "did not throw";
  return {};
}

TEST(Engine, GradientsAccumulateAcrossBackwardCallsUntilZeroGrad) {
  MatD x0(1, 3);
  x0 << 1.0, -2.0, 0.5;
  const TensorD x = param(x0);
  EXPECT_FALSE(x.has_grad());
  EXPECT_EQ(x.grad().size(), 0);
  ag::sum(ag::square(x)).backward();
  EXPECT_TRUE(mat_eq(x.grad(), MatD(2.0 * x0)));
  ag::sum(x * 3.0).backward();  // a second graph over the same leaf
  EXPECT_TRUE(mat_eq(x.grad(), MatD(2.0 * x0.array() + 3.0)));
  TensorD y = x;
  y.zero_grad();
  EXPECT_TRUE(x.has_grad());
  EXPECT_TRUE(mat_eq(x.grad(), MatD::Zero(1, 3)));
  ag::sum(x).backward();
  EXPECT_TRUE(mat_eq(x.grad(), MatD::Ones(1, 3)));
}

TEST(Engine, SparseGradientsAccumulateAcrossBackwardCalls) {
  // pick and slice write through BackwardContext::buffer: it must add to
  // the leaf's gradient from the previous call.
  const TensorD x = param(MatD::Zero(2, 3));
  ag::sum(ag::pick(x, {1, 2})).backward();
  ag::sum(ag::pick(x, {1, 0})).backward();
  MatD expected(2, 3);
  expected << 0, 2, 0, 1, 0, 1;
  EXPECT_TRUE(mat_eq(x.grad(), expected));
  ag::sum(ag::slice_cols(x, 1, 2)).backward();
  expected << 0, 3, 1, 1, 1, 2;
  EXPECT_TRUE(mat_eq(x.grad(), expected));
}

TEST(Engine, BackwardFromNonScalarNeedsAnUpstream) {
  const TensorD x = param(MatD::Ones(2, 3));
  const TensorD y = x * 2.0;
  const std::string what = message_of<ag::ShapeError>([&] { y.backward(); });
  EXPECT_TRUE(starts_with(what, "backward: without an upstream gradient the tensor must be [1 x 1], but it is [2 x 3]"))
      << what;
  EXPECT_FALSE(x.has_grad());
}

TEST(Engine, ExplicitUpstream) {
  Rng rng(51);
  const MatD x0 = random(rng, 2, 3), up = random(rng, 2, 3);
  const TensorD x = param(x0);
  const TensorD y = ag::tanh(x) * 2.0;
  y.backward(up);
  EXPECT_LT(max_abs_diff(x.grad(), MatD(2.0 * up.array() * (1.0 - x0.array().tanh().square()))), 1e-15);
  // The wrong upstream shape is a ShapeError naming both shapes.
  const TensorD z = ag::tanh(x);
  const std::string what = message_of<ag::ShapeError>([&] { z.backward(MatD::Ones(3, 2)); });
  EXPECT_TRUE(starts_with(what, "backward: upstream gradient is [3 x 2] but the tensor is [2 x 3]")) << what;
  // Backward from a leaf: its gradient is the upstream.
  const TensorD leaf = param(x0);
  leaf.backward(up);
  EXPECT_TRUE(mat_eq(leaf.grad(), up));
}

TEST(Engine, ReleasedGraphThrowsAndRetainGraphKeepsIt) {
  TensorD x = param(MatD::Constant(1, 2, 0.3));
  const TensorD f = ag::sum(ag::tanh(x) * 2.0);
  f.backward();
  const MatD once = x.grad();
  const std::string what = message_of<ag::GraphError>([&] { f.backward(); });
  EXPECT_NE(what.find("second time"), std::string::npos) << what;
  EXPECT_NE(what.find("retain_graph"), std::string::npos) << what;
  EXPECT_TRUE(mat_eq(x.grad(), once));  // the failed call changed nothing

  const TensorD g = ag::sum(ag::tanh(x) * 2.0);
  x.mutable_grad().setZero();
  g.backward(ag::BackwardOptions{.retain_graph = true});
  g.backward(ag::BackwardOptions{.retain_graph = true});
  g.backward();
  EXPECT_LT(max_abs_diff(x.grad(), MatD(3.0 * once)), 1e-15);
  EXPECT_THROW(g.backward(), ag::GraphError);
}

TEST(Engine, SharedSubgraphReleasedByAnotherBackward) {
  const TensorD x = param(MatD::Constant(1, 1, 0.5));
  const TensorD h = ag::exp(x);
  const TensorD f1 = h * 2.0, f2 = h * 3.0;
  f1.backward();
  EXPECT_THROW(f2.backward(), ag::GraphError);  // h's node was released by f1's backward
}

TEST(Engine, DetachSharesTheValueAndRecordsNothing) {
  const TensorD x = param(MatD::Constant(2, 2, 1.5));
  const TensorD y = ag::square(x);
  const TensorD d = y.detach();
  EXPECT_EQ(d.value().data(), y.value().data());  // same storage
  EXPECT_FALSE(d.requires_grad());
  EXPECT_TRUE(d.is_leaf());
  EXPECT_STREQ(d.op_name(), "leaf");
  EXPECT_STREQ(y.op_name(), "square");
  const TensorD e = ag::exp(d);
  EXPECT_FALSE(e.requires_grad());
  EXPECT_TRUE(e.is_leaf());
  // Gradient flows around the detached path only: d/dx sum(x * detach(x^2)) = x^2.
  ag::sum(x * d).backward();
  EXPECT_TRUE(mat_eq(x.grad(), MatD::Constant(2, 2, 2.25)));
  EXPECT_THROW(d.backward(MatD::Ones(2, 2)), ag::GraphError);
}

TEST(Engine, NoGradGuardNestsAndIsThreadLocal) {
  const TensorD x = param(MatD::Ones(1, 2));
  EXPECT_TRUE(ag::grad_mode_enabled());
  {
    ag::NoGradGuard outer;
    EXPECT_FALSE(ag::grad_mode_enabled());
    EXPECT_FALSE((x * 2.0).requires_grad());
    {
      ag::NoGradGuard inner;
      EXPECT_FALSE(ag::grad_mode_enabled());
    }
    EXPECT_FALSE(ag::grad_mode_enabled());  // inner restored outer's mode, not "on"
    bool other_mode = false, other_records = false;
    std::thread t([&] {
      other_mode = ag::grad_mode_enabled();
      const TensorD local = param(MatD::Ones(1, 1));
      other_records = ag::exp(local).requires_grad();
    });
    t.join();
    EXPECT_TRUE(other_mode);
    EXPECT_TRUE(other_records);
    const TensorD y = ag::tanh(x);
    EXPECT_FALSE(y.requires_grad());
    EXPECT_TRUE(y.is_leaf());
    EXPECT_THROW(y.backward(MatD::Ones(1, 2)), ag::GraphError);
  }
  EXPECT_TRUE(ag::grad_mode_enabled());
  EXPECT_TRUE((x * 2.0).requires_grad());

  // A guard in another thread does not switch this thread off.
  std::thread t([] {
    ag::NoGradGuard g;
    std::this_thread::yield();
  });
  t.join();
  EXPECT_TRUE(ag::grad_mode_enabled());
}

TEST(Engine, RequiresGradPropagation) {
  const TensorD c = TensorD::constant(MatD::Ones(2, 2));
  const TensorD p = param(MatD::Ones(2, 2));
  EXPECT_FALSE(c.requires_grad());
  EXPECT_TRUE(p.requires_grad());
  EXPECT_FALSE((c + c).requires_grad());
  EXPECT_TRUE((c + p).requires_grad());
  EXPECT_TRUE((p * c).requires_grad());
  EXPECT_TRUE((c + c).is_leaf());  // nothing recorded
  EXPECT_FALSE((c + p).is_leaf());
  EXPECT_STREQ((c + p).op_name(), "add");
  EXPECT_THROW((c * 2.0).backward(MatD::Ones(2, 2)), ag::GraphError);
  // set_requires_grad: leaves only.
  TensorD q = TensorD::leaf(MatD::Ones(1, 1));
  EXPECT_FALSE((q * 2.0).requires_grad());
  q.set_requires_grad(true);
  EXPECT_TRUE((q * 2.0).requires_grad());
  TensorD r = q * 2.0;
  const std::string what = message_of<ag::GraphError>([&] { r.set_requires_grad(false); });
  EXPECT_NE(what.find("mul_scalar"), std::string::npos) << what;
  // A constant operand gets no gradient.
  ag::sum(c * p).backward();
  EXPECT_FALSE(c.has_grad());
  EXPECT_TRUE(mat_eq(p.grad(), MatD::Ones(2, 2)));
}

TEST(Engine, UndefinedTensorIsAGraphError) {
  const TensorD t;
  EXPECT_FALSE(t.defined());
  EXPECT_THROW(t.value(), ag::GraphError);
  EXPECT_THROW(t.backward(), ag::GraphError);
}

// Runs fn on a thread with a small stack, so that recursion over a 100 000
// node graph (in backward or in the destructors) would overflow it for sure.
void run_with_small_stack(const std::function<void()>& fn) {
  pthread_attr_t attr;
  ASSERT_EQ(pthread_attr_init(&attr), 0);
  ASSERT_EQ(pthread_attr_setstacksize(&attr, 1 << 20), 0);  // 1 MiB
  struct Job {
    const std::function<void()>* fn;
    std::exception_ptr error;
  } job{&fn, nullptr};
  pthread_t thread;
  ASSERT_EQ(pthread_create(
                &thread, &attr,
                [](void* p) -> void* {
                  auto* j = static_cast<Job*>(p);
                  try {
                    (*j->fn)();
                  } catch (...) {
                    j->error = std::current_exception();
                  }
                  return nullptr;
                },
                &job),
            0);
  pthread_join(thread, nullptr);
  pthread_attr_destroy(&attr);
  if (job.error) std::rethrow_exception(job.error);
}

TEST(Engine, LongChainBackpropagatesAndIsDestroyedIteratively) {
  constexpr int kOps = 100000;
  double grad = 0.0, value = 0.0;
  run_with_small_stack([&] {
    const TensorD x = param(MatD::Constant(1, 1, 1.0));
    TensorD y = x;
    for (int i = 0; i < kOps; ++i) y = (i % 2 == 0) ? y * 1.00001 : ag::add_scalar(y, 0.0);
    value = y.item();
    y.backward();
    if (!x.has_grad()) throw std::runtime_error("x received no gradient");
    grad = x.grad()(0, 0);
    // y, the only handle to the chain, dies here: 100 000 nodes torn down.
  });
  const double expected = std::pow(1.00001, kOps / 2);
  EXPECT_NEAR(value, expected, 1e-9);
  EXPECT_NEAR(grad, expected, 1e-9);
}

TEST(Engine, LongChainDestroyedWithoutBackwardAndWithAHandleInTheMiddle) {
  run_with_small_stack([] {
    const TensorD x = param(MatD::Constant(1, 1, 0.5));
    TensorD middle;
    TensorD y = x;
    for (int i = 0; i < 50000; ++i) {  // 100 000 nodes
      y = ag::tanh(y) + 0.1;
      if (i == 25000) middle = y;
    }
    y = TensorD();  // tears down the upper half; the middle keeps the lower half
    ASSERT_TRUE(middle.requires_grad());
    middle.backward();  // the lower half is intact
    ASSERT_TRUE(x.has_grad());
    middle = TensorD();
  });
}

TEST(Engine, WideDag) {
  constexpr int kBranches = 50000;  // 100 000 nodes
  double grad = 0.0;
  run_with_small_stack([&] {
    const TensorD x = param(MatD::Constant(1, 1, 2.0));
    // Deep in the adds, wide at x: x feeds 50 000 mul_scalar nodes.
    TensorD acc = TensorD::scalar(0.0);
    for (int i = 0; i < kBranches; ++i) acc = acc + x * static_cast<double>(i % 3);
    acc.backward();
    if (!x.has_grad()) throw std::runtime_error("x received no gradient");
    grad = x.grad()(0, 0);
  });
  double expected = 0.0;
  for (int i = 0; i < kBranches; ++i) expected += i % 3;
  EXPECT_DOUBLE_EQ(grad, expected);

  // Many parallel branches joined by one node.
  run_with_small_stack([] {
    const TensorD x = param(MatD::Constant(1, 1, 0.25));
    std::vector<TensorD> parts;
    for (int i = 0; i < 20000; ++i) parts.push_back(ag::tanh(x * static_cast<double>(i % 5)));
    const TensorD f = ag::sum(ag::concat_cols(parts));
    f.backward();
    if (!x.has_grad()) throw std::runtime_error("x received no gradient");
    double expected_grad = 0.0;
    for (int i = 0; i < 20000; ++i) {
      const double k = i % 5;
      expected_grad += k * (1.0 - std::tanh(0.25 * k) * std::tanh(0.25 * k));
    }
    if (std::abs(x.grad()(0, 0) - expected_grad) > 1e-8 * expected_grad) {
      throw std::runtime_error("wide concat gradient " + std::to_string(x.grad()(0, 0)) +
                               " != " + std::to_string(expected_grad));
    }
  });
}

TEST(Engine, ShapeErrorMessagesNameTheOpAndBothShapes) {
  const TensorD a = TensorD::zeros(3, 5), b = TensorD::zeros(4, 2);
  EXPECT_TRUE(
      starts_with(message_of<ag::ShapeError>([&] { ag::matmul(a, b); }), "matmul: a is [3 x 5] but b is [4 x 2]"));
  EXPECT_EQ(message_of<ag::ShapeError>([&] { ag::matmul(a, b); }),
            "matmul: a is [3 x 5] but b is [4 x 2]; a.cols must equal b.rows");
  const TensorD c = TensorD::zeros(3, 4), d = TensorD::zeros(2, 4);
  for (const auto& [name, fn] :
       std::vector<std::pair<std::string, std::function<void()>>>{{"add", [&] { ag::add(c, d); }},
                                                                  {"sub", [&] { ag::sub(c, d); }},
                                                                  {"mul", [&] { ag::mul(c, d); }},
                                                                  {"div", [&] { ag::div(c, d); }}}) {
    const std::string what = message_of<ag::ShapeError>(fn);
    EXPECT_TRUE(starts_with(what, name + ": a is [3 x 4] but b is [2 x 4]")) << what;
  }
  EXPECT_TRUE(starts_with(message_of<ag::ShapeError>([&] { ag::add(TensorD::zeros(3, 4), TensorD::zeros(3, 2)); }),
                          "add: a is [3 x 4] but b is [3 x 2]"));
  EXPECT_TRUE(starts_with(message_of<ag::ShapeError>([&] {
                            ag::concat_cols<double>({c, d});
                          }),
                          "concat_cols: part 0 is [3 x 4] but part 1 is [2 x 4]"));
  EXPECT_TRUE(starts_with(message_of<ag::ShapeError>([&] {
                            ag::concat_rows<double>({c, TensorD::zeros(3, 1)});
                          }),
                          "concat_rows: part 0 is [3 x 4] but part 1 is [3 x 1]"));
  EXPECT_TRUE(starts_with(message_of<ag::ShapeError>([&] { (void)c.item(); }), "item: tensor is [3 x 4]"));
}

TEST(Engine, PickAndSliceIndexErrors) {
  const TensorD a = TensorD::zeros(2, 3);
  EXPECT_TRUE(
      starts_with(message_of<ag::ValueError>([&] { ag::pick(a, {0}); }), "pick: 1 indices for a tensor with 2 rows"));
  EXPECT_TRUE(starts_with(message_of<ag::ValueError>([&] {
                            ag::pick(a, {0, 3});
                          }),
                          "pick: index 3 in row 1 is outside [0, 3)"));
  EXPECT_TRUE(starts_with(message_of<ag::ValueError>([&] {
                            ag::pick(a, {-1, 0});
                          }),
                          "pick: index -1 in row 0 is outside [0, 3)"));
  EXPECT_TRUE(starts_with(message_of<ag::ValueError>([&] { ag::slice_cols(a, 2, 2); }),
                          "slice_cols: columns [2, 4) are outside a [2 x 3] tensor"));
  EXPECT_TRUE(starts_with(message_of<ag::ValueError>([&] { ag::slice_rows(a, -1, 1); }),
                          "slice_rows: rows [-1, 0) are outside a [2 x 3] tensor"));
  EXPECT_THROW(ag::slice_cols(a, 0, -1), ag::ValueError);
  // Boundary slices are fine, including an empty one.
  EXPECT_EQ(ag::slice_cols(a, 3, 0).cols(), 0);
  EXPECT_EQ(ag::slice_rows(a, 0, 2).rows(), 2);
}

// The same composite in float and double: values and gradients agree.
template <typename T>
struct Composite {
  using Tn = ag::BasicTensor<T>;
  using M = ag::Matrix<T>;
  static std::vector<M> run(const MatD& x0, const MatD& w0, const MatD& b0) {
    const Tn x = Tn::leaf(x0.cast<T>(), true), w = Tn::leaf(w0.cast<T>(), true), b = Tn::leaf(b0.cast<T>(), true);
    const Tn h = ag::tanh(ag::matmul(x, w) + b);
    const Tn p = ag::softmax(h * T(2));
    const Tn f = ag::mean(ag::log(p + T(0.1)) * ag::sigmoid(h)) + ag::sum(ag::pick(ag::log_softmax(h), {1, 0, 2})) +
                 ag::sum(ag::clamp(ag::abs(h), T(0.2), T(0.6)) / (T(2) + ag::exp(h))) +
                 ag::sum(ag::pow(ag::square(h) + T(1), T(-0.5)));
    f.backward();
    return {f.value(), x.grad(), w.grad(), b.grad()};
  }
};

TEST(Engine, FloatAndDoubleAgree) {
  Rng rng(52);
  const MatD x = random(rng, 3, 4), w = random(rng, 4, 3), b = random(rng, 1, 3);
  const auto d = Composite<double>::run(x, w, b);
  const auto f = Composite<float>::run(x, w, b);
  ASSERT_EQ(d.size(), f.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    ASSERT_GT(d[i].size(), 0) << "output " << i;
    EXPECT_LT(max_abs_diff(f[i], d[i]), 1e-5) << "output " << i;
    EXPECT_GT(d[i].cwiseAbs().maxCoeff(), 1e-3) << "output " << i << " is trivially zero";
  }
}

}  // namespace
