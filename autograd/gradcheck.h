#pragma once
/// Gradient checking: the full Jacobian from backward against central finite
/// differences, in double precision (after flashlight's jacobianTestImpl and
/// Stan's expect_ad). Reusable by any model built on the autograd.

#include <functional>
#include <string>
#include <vector>

#include "autograd/tensor.h"

namespace autograd {

/// Tolerances and step for gradcheck. An analytic entry `a` passes against
/// its numeric estimate `n` when |a - n| <= atol + rtol * |n|.
struct GradcheckOptions {
  double eps = 1e-6;   ///< central-difference step
  double atol = 1e-5;  ///< absolute tolerance
  double rtol = 1e-3;  ///< relative tolerance
  /// The inputs' names, in order, for the report ("input 'w' entry (0, 1)");
  /// empty, or fewer names than inputs: the rest are named by their index.
  std::vector<std::string> names;
  GradcheckOptions& set_eps(double v) {
    eps = v;
    return *this;
  }
  GradcheckOptions& set_atol(double v) {
    atol = v;
    return *this;
  }
  GradcheckOptions& set_rtol(double v) {
    rtol = v;
    return *this;
  }
  GradcheckOptions& set_names(std::vector<std::string> v) {
    names = std::move(v);
    return *this;
  }
};

/// What gradcheck found. Converts to bool (true = every entry within tolerance).
struct GradcheckResult {
  bool ok = true;
  std::size_t checked = 0;   ///< Jacobian entries compared
  std::size_t failures = 0;  ///< entries outside tolerance
  // The worst entry (largest |a - n| / (atol + rtol |n|)):
  std::size_t worst_input = 0;                ///< which input tensor
  Eigen::Index worst_row = 0, worst_col = 0;  ///< entry of that input
  Eigen::Index worst_output = 0;              ///< flat (row-major) index of the output entry
  double worst_analytic = 0.0, worst_numeric = 0.0;
  double worst_ratio = 0.0;  ///< |a - n| / (atol + rtol |n|); <= 1 passes
  /// False when fn(inputs) itself has a NaN or infinite entry: then no
  /// Jacobian entry is compared (checked = 0), ok is false and the report
  /// says which output entry is not finite.
  bool value_finite = true;
  /// Perturbed points x +- eps at which fn was not finite (a step across a
  /// domain edge, e.g. log near 0); their Jacobian entries fail, and the
  /// report names the first one.
  std::size_t nonfinite_probes = 0;
  std::string report;  ///< readable summary, including the worst entry

  operator bool() const { return ok; }  // NOLINT: implicit by design (bool ok = gradcheck(...))
};

/// Checks d fn(inputs) / d inputs for every input that requires grad. `fn`
/// may return any shape; each output entry is backpropagated in turn (so the
/// Jacobian is complete), and each input entry is perturbed by +-eps.
/// `fn` must be deterministic. Throws whatever `fn` throws. A value of fn
/// that is not finite is reported, not compared: `gradcheck: FAILED, the
/// function value is not finite: output entry (0, 1) of [2 x 3] is nan`.
GradcheckResult gradcheck(const std::function<TensorD(const std::vector<TensorD>&)>& fn,
                          const std::vector<TensorD>& inputs, const GradcheckOptions& options = {});

}  // namespace autograd
