// The three training steps of the LibTorch comparison (docs/performance.md,
// "Against LibTorch 1.13"), their data and their measurement, shared by
// msp_step.cpp and torch_step.cpp so that both programs train on the same
// numbers. C++17 and the standard library only: torch_step is built as a
// LibTorch user builds, with -std=c++17.
//
// Note [same data, not the same weights]
// Both programs see exactly the inputs and labels below, computed from
// formulas (no random generator whose stream could differ). The initial
// weights come from each library's own default initialisation (both
// PyTorch's U(-1/sqrt(fan_in), 1/sqrt(fan_in)) scheme, from different
// generators): the arithmetic of a step does not depend on the values, so the
// CPU time does not either.
#pragma once

#include <time.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace compare {

/// The MLP's batch: 256 points of two interleaved spirals (class i % 2).
constexpr int kMlpBatch = 256;
/// The LSTM classifier: bit strings of kSeqLen bits, batch kLstmBatch,
/// hidden kLstmHidden; the class is the number of ones (kSeqLen + 1 classes).
constexpr int kSeqLen = 16;
constexpr int kLstmBatch = 64;
constexpr int kLstmHidden = 64;
constexpr int kLstmClasses = kSeqLen + 1;
/// Adam's learning rate, both programs (every other option at its default).
constexpr double kLr = 1e-3;

/// What one process measures.
struct Args {
  std::string model;  ///< mlp64, mlp512 or lstm
  int steps = 0;      ///< timed steps
  int warmup = 0;     ///< untimed steps before them
};

[[noreturn]] inline void usage_error(const char* program, const std::string& what) {
  std::fprintf(stderr, "%s: %s\nusage: %s --model mlp64|mlp512|lstm --steps N [--warmup N]\n", program, what.c_str(),
               program);
  std::exit(2);
}

inline int parse_count(const char* program, const char* flag, const char* v) {
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  if (end == v || *end != '\0' || n < 0 || n > 100000000) {
    usage_error(program, std::string(flag) + " wants a count, got '" + v + "'");
  }
  return static_cast<int>(n);
}

inline Args parse_args(int argc, char** argv) {
  Args a;
  a.warmup = 20;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) usage_error(argv[0], flag + " wants a value");
    const char* v = argv[++i];
    if (flag == "--model") {
      a.model = v;
    } else if (flag == "--steps") {
      a.steps = parse_count(argv[0], "--steps", v);
    } else if (flag == "--warmup") {
      a.warmup = parse_count(argv[0], "--warmup", v);
    } else {
      usage_error(argv[0], "unknown flag " + flag);
    }
  }
  if (a.model != "mlp64" && a.model != "mlp512" && a.model != "lstm") {
    usage_error(argv[0], "--model wants mlp64, mlp512 or lstm");
  }
  if (a.steps < 1) usage_error(argv[0], "--steps wants at least 1");
  return a;
}

/// The hidden width of an MLP model (64 or 512).
inline int mlp_width(const std::string& model) { return model == "mlp64" ? 64 : 512; }

/// Two spirals, row-major [kMlpBatch x 2]: point i of class c = i % 2 at
/// radius r = t and angle t + c pi, t = 0.25 + 3 pi (i / 2) / (kMlpBatch / 2).
inline std::vector<float> spiral_points() {
  std::vector<float> xy(static_cast<std::size_t>(kMlpBatch) * 2);
  const double pi = std::acos(-1.0);
  for (int i = 0; i < kMlpBatch; ++i) {
    const double t = 0.25 + 3.0 * pi * (i / 2) / (kMlpBatch / 2.0);
    const double angle = t + (i % 2) * pi;
    xy[static_cast<std::size_t>(2 * i)] = static_cast<float>(t * std::cos(angle));
    xy[static_cast<std::size_t>(2 * i + 1)] = static_cast<float>(t * std::sin(angle));
  }
  return xy;
}

/// The spirals' classes, i % 2.
inline std::vector<int> spiral_labels() {
  std::vector<int> y(kMlpBatch);
  for (int i = 0; i < kMlpBatch; ++i) y[static_cast<std::size_t>(i)] = i % 2;
  return y;
}

/// Bit t of string i, from splitmix64 of (i, t): a fixed, generator-free stream.
inline int bit_of(int i, int t) {
  std::uint64_t z = static_cast<std::uint64_t>(i) * 1000003u + static_cast<std::uint64_t>(t) + 0x9e3779b97f4a7c15u;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
  z ^= z >> 31;
  return static_cast<int>(z & 1u);
}

/// The bit strings, time-major: bits[t * kLstmBatch + i] (PyTorch's [T x B x 1]).
inline std::vector<float> bit_strings() {
  std::vector<float> bits(static_cast<std::size_t>(kSeqLen) * kLstmBatch);
  for (int t = 0; t < kSeqLen; ++t) {
    for (int i = 0; i < kLstmBatch; ++i)
      bits[static_cast<std::size_t>(t * kLstmBatch + i)] = static_cast<float>(bit_of(i, t));
  }
  return bits;
}

/// The number of ones in each string, the LSTM's classes.
inline std::vector<int> bit_counts() {
  std::vector<int> y(kLstmBatch, 0);
  for (int t = 0; t < kSeqLen; ++t) {
    for (int i = 0; i < kLstmBatch; ++i) y[static_cast<std::size_t>(i)] += bit_of(i, t);
  }
  return y;
}

/// This process's CPU time in seconds (every thread's: CLOCK_PROCESS_CPUTIME_ID).
inline double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Wall time in seconds (CLOCK_MONOTONIC), reported beside the CPU time.
inline double wall_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Runs `step` (returning the step's loss) warmup times untimed, then steps
/// times timed, and prints one JSON line: the implementation, the model, the
/// CPU and wall microseconds per timed step, the first and last loss, and
/// `extra` (already JSON members, or empty).
template <typename Step>
void measure_and_print(const char* impl, const Args& a, Step&& step, const std::string& extra) {
  const double first_loss = step();
  for (int i = 1; i < a.warmup; ++i) step();
  const double cpu0 = cpu_seconds();
  const double wall0 = wall_seconds();
  double last_loss = 0.0;
  for (int i = 0; i < a.steps; ++i) last_loss = step();
  const double cpu_us = 1e6 * (cpu_seconds() - cpu0) / a.steps;
  const double wall_us = 1e6 * (wall_seconds() - wall0) / a.steps;
  std::printf(
      "{\"impl\": \"%s\", \"model\": \"%s\", \"steps\": %d, \"warmup\": %d, \"cpu_us_per_step\": %.3f, "
      "\"wall_us_per_step\": %.3f, \"first_loss\": %.6f, \"last_loss\": %.6f%s%s}\n",
      impl, a.model.c_str(), a.steps, a.warmup, cpu_us, wall_us, first_loss, last_loss, extra.empty() ? "" : ", ",
      extra.c_str());
}

}  // namespace compare
