#include "nn/embedding.h"

#include <memory>
#include <random>
#include <string>

#include "autograd/factory.h"
#include "nn/functional.h"

namespace nn {

EmbeddingOptions::EmbeddingOptions(Eigen::Index num_embeddings, Eigen::Index embedding_dim)
    : num_(num_embeddings), dim_(embedding_dim) {
  if (num_embeddings <= 0 || embedding_dim <= 0) {
    throw Error("Embedding: num_embeddings and embedding_dim must be positive, got " +
                autograd::shape_str(num_embeddings, embedding_dim));
  }
}

EmbeddingOptions& EmbeddingOptions::padding_idx(Eigen::Index index) {
  if (index < -num_ || index >= num_) {
    throw Error("Embedding: padding_idx " + std::to_string(index) + " must be within num_embeddings (" +
                std::to_string(num_) + ")");
  }
  padding_ = index < 0 ? index + num_ : index;
  return *this;
}

template <typename T>
BasicEmbedding<T>::BasicEmbedding(const EmbeddingOptions& options, std::mt19937_64& rng) : options_(options) {
  Tensor w = autograd::randn<T>(options.num_embeddings(), options.embedding_dim(), rng);
  if (options.padding_idx()) w.value().row(*options.padding_idx()).setZero();
  this->register_parameter("weight", std::move(w));
}

template <typename T>
typename BasicEmbedding<T>::Tensor BasicEmbedding<T>::forward(const std::vector<int>& indices) const {
  return functional::embedding(indices, weight(), options_.padding_idx());
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicEmbedding<T>::to_float() const {
  std::mt19937_64 unused(0);  // its draws are overwritten by copy_state
  return detail::finish_twin(*this, std::make_unique<BasicEmbedding<float>>(options_, unused));
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicEmbedding<T>::to_double() const {
  std::mt19937_64 unused(0);  // its draws are overwritten by copy_state
  return detail::finish_twin(*this, std::make_unique<BasicEmbedding<double>>(options_, unused));
}

template class BasicEmbedding<float>;
template class BasicEmbedding<double>;

}  // namespace nn
