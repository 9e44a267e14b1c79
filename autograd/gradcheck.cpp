#include "autograd/gradcheck.h"

#include <cmath>
#include <sstream>

namespace autograd {

namespace {

// Runs fn on fresh leaves that share nothing with the caller's tensors, so
// the caller's gradients are left untouched.
std::vector<TensorD> fresh_leaves(const std::vector<TensorD>& inputs) {
  std::vector<TensorD> out;
  out.reserve(inputs.size());
  for (const TensorD& t : inputs) out.push_back(TensorD::leaf(t.value(), t.requires_grad()));
  return out;
}

}  // namespace

namespace {

// "3", or "'w'" when the caller named input 3 (GradcheckOptions::names).
std::string gradcheck_input_name(const GradcheckOptions& options, std::size_t k) {
  if (k < options.names.size() && !options.names[k].empty()) return "'" + options.names[k] + "'";
  return std::to_string(k);
}

}  // namespace

GradcheckResult gradcheck(const std::function<TensorD(const std::vector<TensorD>&)>& fn,
                          const std::vector<TensorD>& inputs, const GradcheckOptions& options) {
  GradcheckResult result;
  std::vector<TensorD> leaves = fresh_leaves(inputs);
  const TensorD y0 = fn(leaves);
  const Eigen::Index n_out = y0.value().size();
  const Eigen::Index out_rows = y0.rows();
  const Eigen::Index out_cols = y0.cols();

  // Note [non-finite value]: a NaN or infinite value makes every difference
  // quotient NaN, and a report of NaN ratios would send the reader looking
  // for a wrong derivative. Say what is wrong instead and compare nothing.
  const Matrix<double>& v0 = y0.value();
  if (!v0.allFinite()) {
    result.ok = false;
    result.value_finite = false;
    Eigen::Index bad = 0, first = -1;
    for (Eigen::Index o = 0; o < n_out; ++o) {
      if (!std::isfinite(v0(o / out_cols, o % out_cols))) {
        ++bad;
        if (first < 0) first = o;
      }
    }
    std::ostringstream os;
    os.precision(10);
    os << "gradcheck: FAILED, the function value is not finite: output entry (" << first / out_cols << ", "
       << first % out_cols << ") of [" << out_rows << " x " << out_cols << "] is "
       << v0(first / out_cols, first % out_cols);
    if (bad > 1) os << " (" << bad << " of " << n_out << " entries are not finite)";
    os << "; no Jacobian entry was compared";
    result.report = os.str();
    return result;
  }

  // Analytic Jacobian, one backward per output entry: jac[k] is
  // [n_out x numel(input k)] in row-major flattening.
  std::vector<Eigen::MatrixXd> jac(inputs.size());
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    jac[k] = Eigen::MatrixXd::Zero(n_out, inputs[k].value().size());
  }
  if (y0.requires_grad()) {
    for (Eigen::Index o = 0; o < n_out; ++o) {
      std::vector<TensorD> in = fresh_leaves(inputs);
      TensorD y = fn(in);
      Matrix<double> up = Matrix<double>::Zero(out_rows, out_cols);
      up(o / out_cols, o % out_cols) = 1.0;
      y.backward(up);
      for (std::size_t k = 0; k < in.size(); ++k) {
        if (!in[k].requires_grad() || !in[k].has_grad()) continue;
        const Matrix<double>& g = in[k].grad();
        for (Eigen::Index e = 0; e < g.size(); ++e) jac[k](o, e) = g(e / g.cols(), e % g.cols());
      }
    }
  }

  // Numeric Jacobian by central differences, one input entry at a time.
  std::vector<TensorD> probe = fresh_leaves(inputs);
  double worst = -1.0;
  std::size_t probe_input = 0;
  Eigen::Index probe_row = 0, probe_col = 0;
  const char* probe_sign = "+";
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    if (!inputs[k].requires_grad()) continue;
    Matrix<double>& x = probe[k].value();
    for (Eigen::Index e = 0; e < x.size(); ++e) {
      const Eigen::Index r = e / x.cols(), c = e % x.cols();
      const double saved = x(r, c);
      x(r, c) = saved + options.eps;
      const Matrix<double> plus = fn(probe).value();
      x(r, c) = saved - options.eps;
      const Matrix<double> minus = fn(probe).value();
      x(r, c) = saved;
      if (!plus.allFinite() || !minus.allFinite()) {
        if (result.nonfinite_probes == 0) {
          probe_input = k;
          probe_row = r;
          probe_col = c;
          probe_sign = plus.allFinite() ? "-" : "+";
        }
        ++result.nonfinite_probes;
      }
      for (Eigen::Index o = 0; o < n_out; ++o) {
        const double numeric =
            (plus(o / out_cols, o % out_cols) - minus(o / out_cols, o % out_cols)) / (2.0 * options.eps);
        const double analytic = jac[k](o, e);
        const double ratio = std::abs(analytic - numeric) / (options.atol + options.rtol * std::abs(numeric));
        ++result.checked;
        const bool bad = !(ratio <= 1.0);  // also catches NaN
        if (bad) ++result.failures;
        if (ratio > worst || (bad && !(worst > 1.0))) {
          worst = std::isnan(ratio) ? INFINITY : ratio;
          result.worst_input = k;
          result.worst_row = r;
          result.worst_col = c;
          result.worst_output = o;
          result.worst_analytic = analytic;
          result.worst_numeric = numeric;
          result.worst_ratio = worst;
        }
      }
    }
  }
  result.ok = result.failures == 0;

  std::ostringstream os;
  os.precision(10);
  os << "gradcheck: " << (result.ok ? "passed" : "FAILED") << ", " << result.checked << " Jacobian entries, "
     << result.failures << " outside |a - n| <= " << options.atol << " + " << options.rtol << " |n| (eps "
     << options.eps << ")";
  if (result.checked > 0) {
    os << "; worst: input " << gradcheck_input_name(options, result.worst_input) << " entry (" << result.worst_row
       << ", " << result.worst_col << "), output entry " << result.worst_output << ": analytic "
       << result.worst_analytic << " vs numeric " << result.worst_numeric << " (ratio " << result.worst_ratio << ")";
  }
  if (result.nonfinite_probes > 0) {
    os << "; the function value is not finite at " << result.nonfinite_probes << " perturbed point(s), first at input "
       << gradcheck_input_name(options, probe_input) << " entry (" << probe_row << ", " << probe_col << ") "
       << probe_sign << " eps (a step across a domain edge? move the input or lower eps)";
  }
  result.report = os.str();
  return result;
}

}  // namespace autograd
