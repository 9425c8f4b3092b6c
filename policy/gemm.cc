#include "policy/gemm.h"

#include <algorithm>

#include "wcs/common/simd.h"
#if WCS_SIMD_KERNELS
#include "policy/gemm_targets.h"
#endif

namespace wcs::policy::gemm {

template <typename T>
void Multiply(int m, int n, int k, const T* a, std::ptrdiff_t lda, const T* b, std::ptrdiff_t b_row_step,
              std::ptrdiff_t b_col_step, T* c, std::ptrdiff_t ldc, const Epilogue<T>& ep) {
#if WCS_SIMD_KERNELS
  switch (simd::Active()) {
    case simd::Target::kAvx512: return avx512::Multiply<T>(m, n, k, a, lda, b, b_row_step, b_col_step, c, ldc, ep);
    case simd::Target::kAvx2: return avx2::Multiply<T>(m, n, k, a, lda, b, b_row_step, b_col_step, c, ldc, ep);
    case simd::Target::kScalar: break;
  }
#endif
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < m; ++i) {
      T s = 0;
      for (int p = 0; p < k; ++p) s += a[i + p * lda] * b[p * b_row_step + j * b_col_step];
      T& cij = c[i + j * ldc];
      if (ep.accumulate) s = cij + s;
      if (ep.bias != nullptr) s = s + ep.bias[i];
      if (ep.relu) s = std::max(s, T(0));
      if (ep.gate != nullptr) s = s * (ep.gate[i + j * ep.ldg] > 0 ? T(1) : T(0));
      cij = s;
    }
  }
}

bool Vectorised() {
#if WCS_SIMD_KERNELS
  return simd::Active() != simd::Target::kScalar;
#else
  return false;
#endif
}

template void Multiply<double>(int, int, int, const double*, std::ptrdiff_t, const double*, std::ptrdiff_t,
                               std::ptrdiff_t, double*, std::ptrdiff_t, const Epilogue<double>&);
template void Multiply<float>(int, int, int, const float*, std::ptrdiff_t, const float*, std::ptrdiff_t,
                              std::ptrdiff_t, float*, std::ptrdiff_t, const Epilogue<float>&);

}  // namespace wcs::policy::gemm
