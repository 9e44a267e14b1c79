#pragma once
/// Rows summed in SIMD registers: the vector type, an unaligned load, and the
/// walk over a row in blocks of vectors that every register-held kernel uses
/// (Note [sparse rows in registers] and Note [transposed weights in lanes] in
/// selfplay/kernels.h, autograd's sparse_linear in autograd/sparse.cpp).
///
/// A row of `width` >= kSimdLanes<T> elements is covered by vectors of
/// kSimdLanes<T> lanes, walked in blocks of 13, 8, 4, 2 and 1 vectors (a
/// block's accumulators stay in registers: one pass over a row's inputs for
/// up to 52 floats). When `width` is not a multiple of the lane count, the
/// row's last vector starts at width - lanes and overlaps the one before it;
/// a kernel that adds the same values in the same order for every lane then
/// stores the same results there twice, so the sums stay bit-identical to a
/// plain loop's. GCC's vector extension (clang has it too) compiles to SSE2 on
/// x86-64 and to scalar code where there is no SIMD.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstring>

#include <Eigen/Core>

namespace autograd::simd {

/// The 16-byte vector of T.
template <typename T>
struct SimdVec;
template <>
struct SimdVec<float> {
  using type = float __attribute__((vector_size(16)));
};
template <>
struct SimdVec<double> {
  using type = double __attribute__((vector_size(16)));
};

/// Lanes of SimdVec<T>.
template <typename T>
inline constexpr Eigen::Index kSimdLanes = static_cast<Eigen::Index>(sizeof(typename SimdVec<T>::type) / sizeof(T));

/// An unaligned load of one vector V from `p`.
template <typename V>
inline V simd_load(const void* p) {
  V v;
  std::memcpy(&v, p, sizeof(V));
  return v;
}

/// Covers a row of `width` >= kSimdLanes<T> elements: calls
/// `block.template operator()<NV>(c0, last)` for consecutive blocks of NV
/// vectors, the block's first vector at column c0, its last at `last` (c0 +
/// (NV - 1) lanes, or width - lanes for the block that ends the row).
template <typename T, typename Block>
inline void for_each_simd_block(Eigen::Index width, Block&& block) {
  constexpr Eigen::Index L = kSimdLanes<T>;
  const Eigen::Index vectors = (width + L - 1) / L;
  Eigen::Index done = 0;
  auto blocks_of = [&]<int NV>() {
    while (vectors - done >= NV) {
      const Eigen::Index last = done + NV == vectors ? width - L : (done + NV - 1) * L;
      block.template operator()<NV>(done * L, last);
      done += NV;
    }
  };
  blocks_of.template operator()<13>();
  blocks_of.template operator()<8>();
  blocks_of.template operator()<4>();
  blocks_of.template operator()<2>();
  blocks_of.template operator()<1>();
}

}  // namespace autograd::simd
