#include "nn/optim/param_state.h"

#include <cmath>
#include <unordered_map>

namespace nn::optim::detail {

using autograd::Matrix;
using autograd::shape_str;

void require(bool ok, const char* who, const std::string& what) {
  if (!ok) throw Error(std::string(who) + ": " + what);
}

template <typename T>
const Matrix<T>* usable_grad(const char* who, const std::string& name, const autograd::BasicTensor<T>& param) {
  if (!param.has_grad()) return nullptr;
  const Matrix<T>& g = param.grad();
  const Matrix<T>& v = param.value();
  if (g.rows() != v.rows() || g.cols() != v.cols()) {
    throw Error(std::string(who) + ": parameter '" + name + "' is " + shape_str(v.rows(), v.cols()) +
                " but its gradient is " + shape_str(g.rows(), g.cols()));
  }
  return &g;
}

template <typename T>
void prepare_slots(const char* who, const std::string& name, const Matrix<T>& value, std::size_t num_slots,
                   ParamState<T>& state) {
  if (state.step == 0) {
    state.slots.resize(num_slots);
    for (Matrix<T>& s : state.slots) s.setZero(value.rows(), value.cols());
    return;
  }
  for (const Matrix<T>& s : state.slots) {
    if (s.rows() != value.rows() || s.cols() != value.cols()) {
      throw Error(std::string(who) + ": parameter '" + name + "' is now " + shape_str(value.rows(), value.cols()) +
                  " but its optimizer state is " + shape_str(s.rows(), s.cols()) +
                  "; a parameter must keep its shape while it is optimized");
    }
  }
}

template <typename T>
NamedMatrices<T> export_state(const std::vector<std::pair<std::string, autograd::BasicTensor<T>>>& params,
                              const std::vector<ParamState<T>>& state,
                              const std::vector<std::vector<std::string>>& slot_names) {
  NamedMatrices<T> out;
  for (std::size_t i = 0; i < params.size(); ++i) {
    const std::string& name = params[i].first;
    const ParamState<T>& s = state[i];
    const std::vector<std::string>& slots = slot_names[i];
    out.emplace_back(name + ".step", Matrix<T>::Constant(1, 1, static_cast<T>(s.step)));
    for (std::size_t k = 0; k < slots.size(); ++k) {
      if (s.step > 0 && k < s.slots.size()) {
        out.emplace_back(name + "." + slots[k], s.slots[k]);
      } else {
        const Matrix<T>& v = params[i].second.value();
        out.emplace_back(name + "." + slots[k], Matrix<T>::Zero(v.rows(), v.cols()));
      }
    }
  }
  return out;
}

template <typename T>
void import_state(const char* who, const std::vector<std::pair<std::string, autograd::BasicTensor<T>>>& params,
                  const std::vector<std::vector<std::string>>& slot_names, const NamedMatrices<T>& in,
                  std::vector<ParamState<T>>& state) {
  std::unordered_map<std::string, std::size_t> index;
  for (std::size_t k = 0; k < in.size(); ++k) {
    require(index.emplace(in[k].first, k).second, who, "state entry '" + in[k].first + "' appears more than once");
  }
  std::vector<bool> used(in.size(), false);
  auto find = [&](const std::string& key) -> const Matrix<T>& {
    const auto it = index.find(key);
    require(it != index.end(), who, "state entry '" + key + "' is missing");
    used[it->second] = true;
    return in[it->second].second;
  };

  std::vector<ParamState<T>> fresh(params.size());
  for (std::size_t i = 0; i < params.size(); ++i) {
    const std::string& name = params[i].first;
    const Matrix<T>& v = params[i].second.value();
    const Matrix<T>& step = find(name + ".step");
    require(step.rows() == 1 && step.cols() == 1, who,
            "state entry '" + name + ".step' is " + shape_str(step.rows(), step.cols()) + ", expected [1 x 1]");
    const double s = static_cast<double>(step(0, 0));
    // Below 2^53 every integer is exact in a double and fits std::int64_t;
    // a larger value would make the conversion below undefined (found by
    // fuzz_checkpoint: a mutated checkpoint with a step of 2.1e20).
    constexpr double kMaxStep = 9007199254740992.0;  // 2^53
    require(std::isfinite(s) && s >= 0.0 && s == std::floor(s) && s < kMaxStep, who,
            "state entry '" + name + ".step' is " + std::to_string(s) + ", expected a non-negative integer below 2^53");
    fresh[i].step = static_cast<std::int64_t>(s);
    for (const std::string& slot : slot_names[i]) {
      const std::string key = name + "." + slot;
      const Matrix<T>& m = find(key);
      require(m.rows() == v.rows() && m.cols() == v.cols(), who,
              "state entry '" + key + "' is " + shape_str(m.rows(), m.cols()) + " but parameter '" + name + "' is " +
                  shape_str(v.rows(), v.cols()));
      fresh[i].slots.push_back(m);
    }
  }
  for (std::size_t k = 0; k < in.size(); ++k) {
    require(used[k], who, "unexpected state entry '" + in[k].first + "' (no such parameter or slot)");
  }
  state = std::move(fresh);
}

// The macro argument is a type inside template argument lists, where
// parentheses would not parse.
// NOLINTBEGIN(bugprone-macro-parentheses)
#define MSP_OPTIM_STATE_INSTANTIATE(T)                                                                          \
  template const Matrix<T>* usable_grad(const char*, const std::string&, const autograd::BasicTensor<T>&);      \
  template void prepare_slots(const char*, const std::string&, const Matrix<T>&, std::size_t, ParamState<T>&);  \
  template NamedMatrices<T> export_state(const std::vector<std::pair<std::string, autograd::BasicTensor<T>>>&,  \
                                         const std::vector<ParamState<T>>&,                                     \
                                         const std::vector<std::vector<std::string>>&);                         \
  template void import_state(const char*, const std::vector<std::pair<std::string, autograd::BasicTensor<T>>>&, \
                             const std::vector<std::vector<std::string>>&, const NamedMatrices<T>&,             \
                             std::vector<ParamState<T>>&);

MSP_OPTIM_STATE_INSTANTIATE(float)
MSP_OPTIM_STATE_INSTANTIATE(double)
// NOLINTEND(bugprone-macro-parentheses)
#undef MSP_OPTIM_STATE_INSTANTIATE

}  // namespace nn::optim::detail
