#pragma once
// The vector kernels of policy/gemm.h, one namespace per target (policy/gemm_kernels.cc is
// compiled once per target: -march=x86-64-v4 for avx512, -march=x86-64-v3 for avx2). gemm.cc
// chooses among them with wcs::simd::Active(); each has Multiply's contract.

#include <cstddef>

#include "policy/gemm.h"

namespace wcs::policy::gemm {

#define WCS_GEMM_DECLARE_TARGET(ns)                                                                        \
  namespace ns {                                                                                           \
  template <typename T>                                                                                    \
  void Multiply(int m, int n, int k, const T* a, std::ptrdiff_t lda, const T* b, std::ptrdiff_t b_row_step, \
                std::ptrdiff_t b_col_step, T* c, std::ptrdiff_t ldc, const Epilogue<T>& epilogue);         \
  }
WCS_GEMM_DECLARE_TARGET(avx512)
WCS_GEMM_DECLARE_TARGET(avx2)
#undef WCS_GEMM_DECLARE_TARGET

}  // namespace wcs::policy::gemm
