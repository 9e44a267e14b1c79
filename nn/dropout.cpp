#include "nn/dropout.h"

#include <memory>
#include <random>
#include <sstream>
#include <string>

#include "autograd/ops.h"
#include "autograd/random.h"

namespace nn {

namespace {

double checked_dropout_p(double p) {
  if (!(p >= 0.0 && p <= 1.0)) {
    throw Error("Dropout: dropout probability has to be between 0 and 1, but got " + std::to_string(p));
  }
  return p;
}

}  // namespace

template <typename T>
BasicDropout<T>::BasicDropout(double p, std::mt19937_64& rng) : p_(checked_dropout_p(p)), engine_(rng()) {}

template <typename T>
BasicDropout<T>::BasicDropout(double p, std::uint64_t seed) : p_(checked_dropout_p(p)), engine_(seed) {}

template <typename T>
typename BasicDropout<T>::Tensor BasicDropout<T>::forward(const Tensor& x) {
  if (!x.defined()) throw Error("Dropout::forward: x is an undefined tensor");
  if (!this->is_training() || p_ == 0.0) return x;
  // The kept elements' factor 1 / (1 - p), in double as PyTorch computes the
  // scale from a Python float; p = 1 drops everything (PyTorch: zeros).
  const T scale = p_ == 1.0 ? T(0) : static_cast<T>(1.0 / (1.0 - p_));
  autograd::Matrix<T> mask(x.rows(), x.cols());
  for (Eigen::Index r = 0; r < mask.rows(); ++r) {
    for (Eigen::Index c = 0; c < mask.cols(); ++c) mask(r, c) = autograd::uniform01(engine_) >= p_ ? scale : T(0);
  }
  return autograd::mul(x, Tensor::constant(std::move(mask)));
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicDropout<T>::to_float() const {
  auto twin = std::make_unique<BasicDropout<float>>(p_, std::uint64_t{0});
  twin->engine_ = engine_;  // the same masks from here on
  return detail::finish_twin(*this, std::move(twin));
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicDropout<T>::to_double() const {
  auto twin = std::make_unique<BasicDropout<double>>(p_, std::uint64_t{0});
  twin->engine_ = engine_;  // the same masks from here on
  return detail::finish_twin(*this, std::move(twin));
}

template <typename T>
std::string BasicDropout<T>::get_extra_state() const {
  std::ostringstream out;
  out << engine_;
  return out.str();
}

template <typename T>
void BasicDropout<T>::set_extra_state(const std::string& state) {
  std::istringstream in(state);
  std::mt19937_64 engine;
  in >> engine;
  if (in.fail()) throw Error("Dropout::set_extra_state: the state is not a std::mt19937_64 engine's");
  engine_ = engine;
}

template class BasicDropout<float>;
template class BasicDropout<double>;

}  // namespace nn
