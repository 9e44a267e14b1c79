#pragma once
/// nn::Embedding: torch.nn.Embedding, a lookup table of num_embeddings rows
/// of embedding_dim, with PyTorch's parameter name ("weight"), shape,
/// initialisation N(0, 1) and optional padding_idx.

#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn {

/// Options of an Embedding (LibTorch's EmbeddingOptions): sizes and an
/// optional padding_idx, whose row starts at zero and never receives
/// gradient. A negative padding_idx counts from the end, as in PyTorch.
class EmbeddingOptions {
 public:
  /// nn::Error unless both sizes are positive.
  EmbeddingOptions(Eigen::Index num_embeddings, Eigen::Index embedding_dim);
  /// nn::Error unless -num_embeddings <= index < num_embeddings.
  EmbeddingOptions& padding_idx(Eigen::Index index);
  Eigen::Index num_embeddings() const { return num_; }
  Eigen::Index embedding_dim() const { return dim_; }
  /// The padding row in [0, num_embeddings), if any.
  std::optional<Eigen::Index> padding_idx() const { return padding_; }

 private:
  Eigen::Index num_;
  Eigen::Index dim_;
  std::optional<Eigen::Index> padding_;
};

/// A lookup table with parameter "weight" [num_embeddings x embedding_dim],
/// drawn N(0, 1) from the caller's generator row-major as autograd::randn,
/// then the padding row zeroed (torch.nn.Embedding's reset_parameters).
template <typename T>
class BasicEmbedding : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;

  BasicEmbedding(const EmbeddingOptions& options, std::mt19937_64& rng);
  BasicEmbedding(Eigen::Index num_embeddings, Eigen::Index embedding_dim, std::mt19937_64& rng)
      : BasicEmbedding(EmbeddingOptions(num_embeddings, embedding_dim), rng) {}

  /// indices (N entries in [0, num_embeddings)) -> [N x embedding_dim], row i
  /// = weight row indices[i] (nn::functional::embedding).
  Tensor forward(const std::vector<int>& indices) const;
  Tensor& weight() { return this->parameter("weight"); }
  const Tensor& weight() const { return this->parameter("weight"); }
  const EmbeddingOptions& options() const { return options_; }

 private:
  EmbeddingOptions options_;
};

using Embedding = BasicEmbedding<float>;
using EmbeddingD = BasicEmbedding<double>;

extern template class BasicEmbedding<float>;
extern template class BasicEmbedding<double>;

}  // namespace nn
