// `msp selftest`: gradient-checks every autograd op on seeded random inputs
// and prints one line per check. A quick way for a user to see that the
// engine on their machine computes correct derivatives.
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "autograd/autograd.h"
#include "bin/commands.h"

namespace msp_cli {

namespace {

using autograd::TensorD;
using Mat = autograd::Matrix<double>;
using Fn = std::function<TensorD(const std::vector<TensorD>&)>;

struct Check {
  std::string name;
  Fn fn;
  std::vector<std::pair<int, int>> shapes;
  enum Domain { Any, Positive, AwayFromZero } domain = Any;
};

Mat random_matrix(int r, int c, Check::Domain d, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat m(r, c);
  for (int i = 0; i < r; ++i) {
    for (int j = 0; j < c; ++j) {
      double v = u(rng);
      if (d == Check::Positive) v = 0.5 + std::abs(v);
      if (d == Check::AwayFromZero) v = (v < 0 ? -0.2 : 0.2) + v;
      m(i, j) = v;
    }
  }
  return m;
}

std::vector<Check> checks() {
  using namespace autograd;
  auto sparse_batch = [] {
    SparseMatrix<double> x(3, 7);
    x.insert(0, 1) = 1.0;
    x.insert(0, 4) = 0.5;
    x.insert(1, 4) = -2.0;
    x.insert(2, 6) = 1.0;
    x.makeCompressed();
    return x;
  };
  return {
      {"add (broadcast row)", [](auto& in) { return sum(tanh(in[0] + in[1])); }, {{4, 3}, {1, 3}}},
      {"sub (broadcast col)", [](auto& in) { return sum(tanh(in[0] - in[1])); }, {{4, 3}, {4, 1}}},
      {"mul", [](auto& in) { return sum(in[0] * in[1]); }, {{3, 3}, {3, 3}}},
      {"div", [](auto& in) { return sum(in[0] / in[1]); }, {{3, 2}, {3, 2}}, Check::Positive},
      {"scalar ops", [](auto& in) { return sum(2.0 - (in[0] * 3.0 + 1.0) / 2.0); }, {{2, 3}}},
      {"matmul", [](auto& in) { return sum(tanh(matmul(in[0], in[1]))); }, {{3, 4}, {4, 2}}},
      {"transpose", [](auto& in) { return sum(matmul(transpose(in[0]), in[0])); }, {{3, 2}}},
      {"sum/mean dims", [](auto& in) { return sum(tanh(mean(in[0], 0)) + sum(tanh(sum(in[0], 1)))); }, {{3, 4}}},
      {"relu", [](auto& in) { return sum(relu(in[0]) * in[0]); }, {{3, 4}}, Check::AwayFromZero},
      {"sigmoid/exp/log", [](auto& in) { return sum(log(sigmoid(in[0]) + exp(in[0]))); }, {{2, 3}}, Check::Positive},
      {"pow/square/abs",
       [](auto& in) { return sum(pow(in[0], 1.5) + square(in[0]) + abs(in[0])); },
       {{2, 3}},
       Check::Positive},
      {"clamp", [](auto& in) { return sum(square(clamp(in[0], -0.5, 0.5))); }, {{3, 3}}},
      {"softmax", [](auto& in) { return sum(softmax(in[0]) * in[1]); }, {{3, 5}, {3, 5}}},
      {"log_softmax + pick",
       [](auto& in) {
         return sum(pick(log_softmax(in[0]), {0, 4, 2}));
       },
       {{3, 5}}},
      {"concat/slice",
       [](auto& in) {
         auto c = concat_cols(std::vector<TensorD>{in[0], in[1]});
         return sum(square(slice_cols(c, 1, 3)) + sum(concat_rows(std::vector<TensorD>{in[0], in[0]}), 0) * 0.0 +
                    sum(tanh(slice_rows(c, 1, 1))));
       },
       {{2, 2}, {2, 3}}},
      {"reused node",
       [](auto& in) {
         auto y = tanh(in[0]);
         return sum(y * y + y);
       },
       {{3, 3}}},
      {"sparse_linear",
       [sparse_batch](auto& in) { return sum(tanh(sparse_linear(sparse_batch(), in[0], in[1]))); },
       {{4, 7}, {1, 4}}},
      {"sparse_matmul", [sparse_batch](auto& in) { return sum(tanh(sparse_matmul(sparse_batch(), in[0]))); }, {{7, 2}}},
  };
}

int run_selftest(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  int failed = 0;
  const auto start = std::chrono::steady_clock::now();
  const auto all = checks();
  for (const Check& c : all) {
    std::vector<TensorD> inputs;
    for (auto [r, k] : c.shapes) inputs.push_back(TensorD::leaf(random_matrix(r, k, c.domain, rng), true));
    const autograd::GradcheckResult res = autograd::gradcheck(c.fn, inputs);
    fmt::print("{:<22} {:>4} entries  worst ratio {:9.2e}  {}\n", c.name, res.checked, res.worst_ratio,
               res.ok ? "ok" : "FAILED");
    if (!res.ok) {
      fmt::print("  {}\n", res.report);
      ++failed;
    }
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("selftest: {} of {} gradient checks passed in {:.3f} s (seed {})\n", all.size() - failed, all.size(), secs,
             seed);
  return failed == 0 ? kOk : kMismatch;
}

}  // namespace

void add_selftest_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("selftest", "Gradient-check every autograd op on random inputs");
  auto seed = std::make_shared<std::uint64_t>(1);
  cmd->add_option("--seed", *seed, "Seed of the random inputs")->check(non_negative_integer())->capture_default_str();
  cmd->footer("Example:\n  msp selftest --seed 7\nExit code 0 when every check passes, 1 otherwise.");
  cmd->callback([seed] {
    const int rc = run_selftest(*seed);
    if (rc != kOk) throw Exit{rc, "selftest: some gradient checks failed"};
  });
}

}  // namespace msp_cli
