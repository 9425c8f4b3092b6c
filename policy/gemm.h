#pragma once
// The network's matrix products, without packing: C = A B for a small A (the layer's rows, at most
// a few hundred) and a B that is read in place through element strides, with the layer's epilogue
// (bias, ReLU, ReLU-derivative gate, accumulate) applied while the block is in registers.
//
// Eigen's general product packs both operands into panels and zeroes the destination before every
// product; for the policy's shapes (64 x 21 and 64 x 64 weights, batches of hundreds of columns)
// packing and zeroing were a fifth of a training iteration (perf). The kernel keeps a 2-vector x
// NR-column block of C in registers and reads A's columns and B's entries directly: NR = 8 with
// AVX-512, 6 with AVX2 (policy/gemm_kernels.cc, chosen at run time by wcs/common/simd.h); on the
// scalar target it is a plain loop (the same arithmetic, one column at a time).

#include <cstddef>

namespace wcs::policy::gemm {

/// What happens to a block of A B before it is stored in C (applied in this order).
template <typename T>
struct Epilogue {
  bool accumulate = false;         ///< C += A B instead of C = A B
  const T* bias = nullptr;         ///< + bias[i] for row i
  bool relu = false;               ///< max(0, .)
  const T* gate = nullptr;         ///< * (gate(i, j) > 0 ? 1 : 0), gate column-major with leading dimension ldg
  std::ptrdiff_t ldg = 0;
};

/// C (m x n, column-major, leading dimension ldc) = A (m x k, column-major, lda) * B, where
/// B(p, j) = b[p * b_row_step + j * b_col_step]: (1, ldb) for a column-major B, (ldb, 1) for the
/// transpose of a column-major matrix. C must not overlap A, B or the gate.
/// Each entry is sum_p A(i, p) B(p, j) accumulated in increasing p with fused multiply-adds.
template <typename T>
void Multiply(int m, int n, int k, const T* a, std::ptrdiff_t lda, const T* b, std::ptrdiff_t b_row_step,
              std::ptrdiff_t b_col_step, T* c, std::ptrdiff_t ldc, const Epilogue<T>& epilogue = {});

/// True when Multiply uses a vector kernel (the active target, wcs::simd::Active(), is not scalar).
bool Vectorised();

}  // namespace wcs::policy::gemm
