#include "autograd/sparse.h"

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "autograd/simd_blocks.h"

namespace autograd {

namespace {

// Note [sparse sums in registers]
// sparse_linear's forward adds, for each batch row i, the weight rows of its
// nonzeros into y(i, :), and its backward adds g(i, :) into the weight's
// gradient row of each nonzero. Through Eigen's `yi += v * row` each nonzero
// loads and stores the whole output row (F = 50 on MazeBase) with a
// run-time size. The kernels here hold up to 13 SIMD vectors of the output
// row in local accumulators (registers) across the row's nonzeros, as
// selfplay/kernels.h does for the rollout (Note [sparse rows in registers]
// there): each output element still adds its products in the same order,
// each product rounded first (-ffp-contract=off), so the results are
// bit-identical (autograd's sparse tests compare them with the plain loops).
// The last vector of a row whose width is not a multiple of the lane count
// overlaps the one before it and recomputes the same values
// (autograd/simd_blocks.h).
using simd::simd_load;
using simd::SimdVec;

// Columns [c0, c0 + NV lanes) of y (the last vector at `last` when this block
// ends the row) = init (zeros if null) + sum_k val[k] * rows[idx[k]].
template <typename T, int NV>
void sparse_sum_block(const T* init, const T* rows, Eigen::Index width, const int* idx, const T* val, Eigen::Index n,
                      Eigen::Index c0, Eigen::Index last, T* y) {
  using V = typename SimdVec<T>::type;
  constexpr Eigen::Index L = sizeof(V) / sizeof(T);
  Eigen::Index col[NV];
#pragma GCC unroll 16
  for (int k = 0; k < NV; ++k) col[k] = k + 1 == NV ? last : c0 + k * L;
  V acc[NV];
#pragma GCC unroll 16
  for (int k = 0; k < NV; ++k) acc[k] = init != nullptr ? simd_load<V>(init + col[k]) : V{};
  for (Eigen::Index e = 0; e < n; ++e) {
    const T v = val[e];
    const T* row = rows + static_cast<Eigen::Index>(idx[e]) * width;
#pragma GCC unroll 16
    for (int k = 0; k < NV; ++k) acc[k] += v * simd_load<V>(row + col[k]);
  }
#pragma GCC unroll 16
  for (int k = 0; k < NV; ++k) std::memcpy(y + col[k], &acc[k], sizeof(V));
}

// y[c] = init[c] (0 if null) + val[0] rows[idx[0]][c] + val[1] rows[idx[1]][c]
// + ..., in that order, for c < width; `rows` has `width` columns, row-major.
// y must not overlap `rows` or `init`.
template <typename T>
void sparse_sum_rows(const T* init, const T* rows, Eigen::Index width, const int* idx, const T* val, Eigen::Index n,
                     T* y) {
  constexpr Eigen::Index L = simd::kSimdLanes<T>;
  if (width < L) {
    for (Eigen::Index c = 0; c < width; ++c) {
      T acc = init != nullptr ? init[c] : T(0);
      for (Eigen::Index e = 0; e < n; ++e) acc += val[e] * rows[static_cast<Eigen::Index>(idx[e]) * width + c];
      y[c] = acc;
    }
    return;
  }
  simd::for_each_simd_block<T>(width, [&]<int NV>(Eigen::Index c0, Eigen::Index last) {
    sparse_sum_block<T, NV>(init, rows, width, idx, val, n, c0, last, y);
  });
}

}  // namespace

template <typename T>
BasicTensor<T> sparse_matmul(const SparseMatrix<T>& A, const BasicTensor<T>& W) {
  if (A.cols() != W.rows()) {
    throw ShapeError("sparse_matmul: A is " + shape_str(A.rows(), A.cols()) + " but W is " +
                     shape_str(W.rows(), W.cols()) + "; A.cols must equal W.rows");
  }
  Matrix<T> v = A * W.value();
  auto a = std::make_shared<const SparseMatrix<T>>(A);
  return BasicTensor<T>::make_result(
      "sparse_matmul", std::move(v), {&W},
      [a](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.accumulate(0, Matrix<T>(a->transpose() * g)); });
}

template <typename T>
BasicTensor<T> sparse_linear(const SparseMatrix<T>& x, const BasicTensor<T>& W, const BasicTensor<T>& b) {
  if (x.cols() != W.cols()) {
    throw ShapeError("sparse_linear: x is " + shape_str(x.rows(), x.cols()) + " but weight is " +
                     shape_str(W.rows(), W.cols()) + "; x.cols must equal weight.cols (in_features)");
  }
  const bool has_bias = b.defined();
  if (has_bias && (b.rows() != 1 || b.cols() != W.rows())) {
    throw ShapeError("sparse_linear: bias is " + shape_str(b.rows(), b.cols()) + " but weight is " +
                     shape_str(W.rows(), W.cols()) + "; bias must be [1 x out_features]");
  }
  // Note [input-major accumulation]: Matrix is row-major, so a column
  // W(:, j) of PyTorch's [out x in] layout strides by `in` (15 600 floats on
  // MazeBase): every nonzero would touch `out` cache lines. One dense
  // transpose per call makes it the contiguous row Wt(j, :) instead, and the
  // backward accumulates into a contiguous [in x out] buffer that it adds,
  // transposed, to W's gradient once. The per-element summation order is
  // unchanged (over the nonzeros of a row, in storage order), so results are
  // identical to the direct loops.
  const Eigen::Index out = W.rows();
  const Matrix<T> wt = W.value().transpose();
  auto xc = std::make_shared<SparseMatrix<T>>(x);
  xc->makeCompressed();  // the nonzeros of row i at [outer[i], outer[i + 1]), in their order
  Matrix<T> y(x.rows(), out);
  // Note [sparse sums in registers]: y(i, :) = b + v wt(j, :) + ... over the
  // nonzeros of row i in storage order (from zeros without a bias).
  const int* outer = xc->outerIndexPtr();
  const T* bias = has_bias ? b.value().data() : nullptr;
  for (Eigen::Index i = 0; i < xc->outerSize(); ++i) {
    sparse_sum_rows<T>(bias, wt.data(), out, xc->innerIndexPtr() + outer[i], xc->valuePtr() + outer[i],
                       outer[i + 1] - outer[i], y.data() + i * out);
  }
  std::shared_ptr<const SparseMatrix<T>> xs = std::move(xc);
  auto backward = [xs, has_bias](const Matrix<T>& g, BackwardContext<T>& ctx) {
    if (ctx.wants(0)) {
      const Eigen::Index in = xs->cols(), width = g.cols();
      Matrix<T> gwt = Matrix<T>::Zero(in, width);  // see Note [input-major accumulation]
      // gwt(j, :) sums v g(i, :) over the nonzeros (i, j, v) of column j in
      // the order the rows visit them (i ascending, then storage order). A
      // stable counting sort by column lists them in that order, so each
      // gradient row is summed in registers in one go (Note [sparse sums in
      // registers]) with the same additions as the row-by-row scatter.
      const int* outer = xs->outerIndexPtr();
      const int* inner = xs->innerIndexPtr();
      const T* vals = xs->valuePtr();
      const auto nnz = static_cast<std::size_t>(outer[xs->outerSize()]);
      std::vector<int> start(static_cast<std::size_t>(in) + 1, 0);
      for (std::size_t k = 0; k < nnz; ++k) ++start[static_cast<std::size_t>(inner[k]) + 1];
      for (std::size_t j = 0; j < static_cast<std::size_t>(in); ++j) start[j + 1] += start[j];
      std::vector<int> next(start.begin(), start.end() - 1), rows_of(nnz);
      std::vector<T> vals_of(nnz);
      for (Eigen::Index i = 0; i < xs->outerSize(); ++i) {
        for (int k = outer[i]; k < outer[i + 1]; ++k) {
          const auto p = static_cast<std::size_t>(next[static_cast<std::size_t>(inner[k])]++);
          rows_of[p] = static_cast<int>(i);
          vals_of[p] = vals[k];
        }
      }
      for (Eigen::Index j = 0; j < in; ++j) {
        const int b0 = start[static_cast<std::size_t>(j)], b1 = start[static_cast<std::size_t>(j) + 1];
        if (b1 > b0) {
          sparse_sum_rows<T>(nullptr, g.data(), width, rows_of.data() + b0, vals_of.data() + b0, b1 - b0,
                             gwt.data() + j * width);
        }
      }
      ctx.buffer(0) += gwt.transpose();
    }
    if (has_bias && ctx.wants(1)) ctx.accumulate(1, Matrix<T>(g.colwise().sum()));
  };
  if (has_bias) return BasicTensor<T>::make_result("sparse_linear", std::move(y), {&W, &b}, backward);
  return BasicTensor<T>::make_result("sparse_linear", std::move(y), {&W}, backward);
}

template BasicTensor<float> sparse_matmul(const SparseMatrix<float>&, const BasicTensor<float>&);
template BasicTensor<double> sparse_matmul(const SparseMatrix<double>&, const BasicTensor<double>&);
template BasicTensor<float> sparse_linear(const SparseMatrix<float>&, const BasicTensor<float>&,
                                          const BasicTensor<float>&);
template BasicTensor<double> sparse_linear(const SparseMatrix<double>&, const BasicTensor<double>&,
                                           const BasicTensor<double>&);

}  // namespace autograd
