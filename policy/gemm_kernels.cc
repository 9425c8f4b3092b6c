// The vector kernels of policy/gemm.h. This file is compiled once per target (CMake
// wcs_simd_kernels: WCS_SIMD_NS is the target's namespace, the -march its instruction set) and
// must not use out-of-line library templates (std::min, containers): their instantiations would
// be shared, under one name, by every target's object, and the linker keeps any one of them.
//
// Block of C in registers: 2 vectors of rows x NR columns, the whole inner dimension; every
// entry is sum_p A(i, p) B(p, j) in increasing p with fused multiply-adds, so the targets agree
// to the bit (lane width changes which entries share a vector, not the arithmetic of an entry).

#include <immintrin.h>

#include <cstddef>

#include "policy/gemm_targets.h"

#ifndef WCS_SIMD_NS
#error "policy/gemm_kernels.cc is compiled per target by wcs_simd_kernels (CMakeLists.txt)"
#endif

namespace wcs::policy::gemm::WCS_SIMD_NS {

namespace {

inline int Min(int a, int b) { return a < b ? a : b; }

template <typename T>
struct V;

#if defined(__AVX512F__)
constexpr int kColumns = 8;  // 16 of the 32 registers hold the block

template <>
struct V<double> {
  using R = __m512d;
  using Mask = __mmask8;
  static constexpr int kLanes = 8;
  static Mask FirstLanes(int n) { return n >= 8 ? Mask(0xff) : n <= 0 ? Mask(0) : static_cast<Mask>((1u << n) - 1u); }
  static R Load(const double* p, Mask m) { return _mm512_maskz_loadu_pd(m, p); }
  static R LoadU(const double* p) { return _mm512_loadu_pd(p); }
  static void StoreU(double* p, R v) { _mm512_storeu_pd(p, v); }
  static void Store(double* p, R v, Mask m) { _mm512_mask_storeu_pd(p, m, v); }
  static R Set1(double x) { return _mm512_set1_pd(x); }
  static R Zero() { return _mm512_setzero_pd(); }
  static R Fma(R a, R b, R c) { return _mm512_fmadd_pd(a, b, c); }
  static R Add(R a, R b) { return _mm512_add_pd(a, b); }
  static R Mul(R a, R b) { return _mm512_mul_pd(a, b); }
  // max(0, v) with v's NaN kept, as Eigen's cwiseMax(0) and std::max(v, 0) do.
  static R Relu(R v) { return _mm512_max_pd(_mm512_setzero_pd(), v); }
  static R Step(R g) { return _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(g, _mm512_setzero_pd(), _CMP_GT_OQ), _mm512_set1_pd(1.0)); }
};

template <>
struct V<float> {
  using R = __m512;
  using Mask = __mmask16;
  static constexpr int kLanes = 16;
  static Mask FirstLanes(int n) { return n >= 16 ? Mask(0xffff) : n <= 0 ? Mask(0) : static_cast<Mask>((1u << n) - 1u); }
  static R Load(const float* p, Mask m) { return _mm512_maskz_loadu_ps(m, p); }
  static R LoadU(const float* p) { return _mm512_loadu_ps(p); }
  static void StoreU(float* p, R v) { _mm512_storeu_ps(p, v); }
  static void Store(float* p, R v, Mask m) { _mm512_mask_storeu_ps(p, m, v); }
  static R Set1(float x) { return _mm512_set1_ps(x); }
  static R Zero() { return _mm512_setzero_ps(); }
  static R Fma(R a, R b, R c) { return _mm512_fmadd_ps(a, b, c); }
  static R Add(R a, R b) { return _mm512_add_ps(a, b); }
  static R Mul(R a, R b) { return _mm512_mul_ps(a, b); }
  static R Relu(R v) { return _mm512_max_ps(_mm512_setzero_ps(), v); }
  static R Step(R g) { return _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(g, _mm512_setzero_ps(), _CMP_GT_OQ), _mm512_set1_ps(1.0f)); }
};
#elif defined(__AVX2__) && defined(__FMA__)
constexpr int kColumns = 6;  // 12 of the 16 registers hold the block, 3 the operands

// Masked loads and stores by vmaskmov (lanes outside the mask are neither read nor written).
template <>
struct V<double> {
  using R = __m256d;
  using Mask = __m256i;
  static constexpr int kLanes = 4;
  static Mask FirstLanes(int n) { return _mm256_cmpgt_epi64(_mm256_set1_epi64x(n), _mm256_setr_epi64x(0, 1, 2, 3)); }
  static R Load(const double* p, Mask m) { return _mm256_maskload_pd(p, m); }
  static R LoadU(const double* p) { return _mm256_loadu_pd(p); }
  static void StoreU(double* p, R v) { _mm256_storeu_pd(p, v); }
  static void Store(double* p, R v, Mask m) { _mm256_maskstore_pd(p, m, v); }
  static R Set1(double x) { return _mm256_set1_pd(x); }
  static R Zero() { return _mm256_setzero_pd(); }
  static R Fma(R a, R b, R c) { return _mm256_fmadd_pd(a, b, c); }
  static R Add(R a, R b) { return _mm256_add_pd(a, b); }
  static R Mul(R a, R b) { return _mm256_mul_pd(a, b); }
  // vmaxpd returns its second operand when either is NaN: max(0, NaN) = NaN, as with AVX-512.
  static R Relu(R v) { return _mm256_max_pd(_mm256_setzero_pd(), v); }
  static R Step(R g) { return _mm256_and_pd(_mm256_cmp_pd(g, _mm256_setzero_pd(), _CMP_GT_OQ), _mm256_set1_pd(1.0)); }
};

template <>
struct V<float> {
  using R = __m256;
  using Mask = __m256i;
  static constexpr int kLanes = 8;
  static Mask FirstLanes(int n) { return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7)); }
  static R Load(const float* p, Mask m) { return _mm256_maskload_ps(p, m); }
  static R LoadU(const float* p) { return _mm256_loadu_ps(p); }
  static void StoreU(float* p, R v) { _mm256_storeu_ps(p, v); }
  static void Store(float* p, R v, Mask m) { _mm256_maskstore_ps(p, m, v); }
  static R Set1(float x) { return _mm256_set1_ps(x); }
  static R Zero() { return _mm256_setzero_ps(); }
  static R Fma(R a, R b, R c) { return _mm256_fmadd_ps(a, b, c); }
  static R Add(R a, R b) { return _mm256_add_ps(a, b); }
  static R Mul(R a, R b) { return _mm256_mul_ps(a, b); }
  static R Relu(R v) { return _mm256_max_ps(_mm256_setzero_ps(), v); }
  static R Step(R g) { return _mm256_and_ps(_mm256_cmp_ps(g, _mm256_setzero_ps(), _CMP_GT_OQ), _mm256_set1_ps(1.0f)); }
};
#else
#error "policy/gemm_kernels.cc: the target has neither AVX-512 nor AVX2 + FMA"
#endif

// Where a block's sums start and end when the inner dimension is split into chunks (Multiply
// for long k): the partial sums of a chunk are stored in `partial` (column j of the block at
// partial + j * 2L, full vectors) and the next chunk continues from them, so every entry is still
// one chain of fused multiply-adds in increasing p from 0; the epilogue is applied after the last.
template <typename T>
struct Chunk {
  T* partial = nullptr;  ///< null: the whole inner dimension in one go
  bool first = true;     ///< start from 0 (else from partial)
  bool last = true;      ///< apply the epilogue and store to C (else store to partial)
};

// One block of C: `rows` <= 2 vectors of rows, NR columns, the whole inner dimension (or one
// chunk of it).
// kFull: rows == 2 vectors, so that A and C are read and written with plain (unmasked) loads
// and stores; AVX2's masked ones (vmaskmov) cost more. The arithmetic is the same.
template <typename T, int NR, bool kFull>
void BlockImpl(int rows, int k, const T* a, std::ptrdiff_t lda, const T* b, std::ptrdiff_t bs_r, std::ptrdiff_t bs_c,
               T* c, std::ptrdiff_t ldc, const Epilogue<T>& ep, int i0, int j0, const Chunk<T>& chunk) {
  using W = V<T>;
  using R = typename W::R;
  constexpr int L = W::kLanes;
  const auto m0 = W::FirstLanes(rows), m1 = W::FirstLanes(rows - L);
  R acc0[NR], acc1[NR];
  if (chunk.first) {
#pragma GCC unroll 8
    for (int j = 0; j < NR; ++j) acc0[j] = acc1[j] = W::Zero();
  } else {
#pragma GCC unroll 8
    for (int j = 0; j < NR; ++j) {
      acc0[j] = W::LoadU(chunk.partial + j * 2 * L);
      acc1[j] = W::LoadU(chunk.partial + j * 2 * L + L);
    }
  }
  const T* ap = a;
  const T* bp = b;
  if (rows > L) {
    for (int p = 0; p < k; ++p, ap += lda, bp += bs_r) {
      const R a0 = kFull ? W::LoadU(ap) : W::Load(ap, m0), a1 = kFull ? W::LoadU(ap + L) : W::Load(ap + L, m1);
#pragma GCC unroll 8
      for (int j = 0; j < NR; ++j) {
        const R bj = W::Set1(bp[j * bs_c]);
        acc0[j] = W::Fma(a0, bj, acc0[j]);
        acc1[j] = W::Fma(a1, bj, acc1[j]);
      }
    }
  } else {
    for (int p = 0; p < k; ++p, ap += lda, bp += bs_r) {
      const R a0 = W::Load(ap, m0);
#pragma GCC unroll 8
      for (int j = 0; j < NR; ++j) acc0[j] = W::Fma(a0, W::Set1(bp[j * bs_c]), acc0[j]);
    }
  }
  if (!chunk.last) {
#pragma GCC unroll 8
    for (int j = 0; j < NR; ++j) {
      W::StoreU(chunk.partial + j * 2 * L, acc0[j]);
      W::StoreU(chunk.partial + j * 2 * L + L, acc1[j]);
    }
    return;
  }
#pragma GCC unroll 8
  for (int j = 0; j < NR; ++j) {
    T* cj = c + j * ldc;
    R v0 = acc0[j], v1 = acc1[j];
    if (ep.accumulate) {
      v0 = W::Add(kFull ? W::LoadU(cj) : W::Load(cj, m0), v0);
      v1 = W::Add(kFull ? W::LoadU(cj + L) : W::Load(cj + L, m1), v1);
    }
    if (ep.bias != nullptr) {
      v0 = W::Add(v0, kFull ? W::LoadU(ep.bias + i0) : W::Load(ep.bias + i0, m0));
      v1 = W::Add(v1, kFull ? W::LoadU(ep.bias + i0 + L) : W::Load(ep.bias + i0 + L, m1));
    }
    if (ep.relu) {
      v0 = W::Relu(v0);
      v1 = W::Relu(v1);
    }
    if (ep.gate != nullptr) {
      const T* g = ep.gate + i0 + (j0 + j) * ep.ldg;
      v0 = W::Mul(v0, W::Step(kFull ? W::LoadU(g) : W::Load(g, m0)));
      v1 = W::Mul(v1, W::Step(kFull ? W::LoadU(g + L) : W::Load(g + L, m1)));
    }
    if (kFull) {
      W::StoreU(cj, v0);
      W::StoreU(cj + L, v1);
    } else {
      W::Store(cj, v0, m0);
      if (rows > L) W::Store(cj + L, v1, m1);
    }
  }
}

template <typename T, int NR>
void Block(int rows, int k, const T* a, std::ptrdiff_t lda, const T* b, std::ptrdiff_t bs_r, std::ptrdiff_t bs_c, T* c,
           std::ptrdiff_t ldc, const Epilogue<T>& ep, int i0, int j0, const Chunk<T>& chunk = {}) {
  if (rows == 2 * V<T>::kLanes)
    BlockImpl<T, NR, true>(rows, k, a, lda, b, bs_r, bs_c, c, ldc, ep, i0, j0, chunk);
  else
    BlockImpl<T, NR, false>(rows, k, a, lda, b, bs_r, bs_c, c, ldc, ep, i0, j0, chunk);
}

template <typename T, int NR>
void Columns(int m, int k, const T* a, std::ptrdiff_t lda, const T* b, std::ptrdiff_t bs_r, std::ptrdiff_t bs_c, T* c,
             std::ptrdiff_t ldc, const Epilogue<T>& ep, int j0) {
  constexpr int MR = 2 * V<T>::kLanes;
  for (int i0 = 0; i0 < m; i0 += MR)
    Block<T, NR>(Min(MR, m - i0), k, a + i0, lda, b, bs_r, bs_c, c + i0, ldc, ep, i0, j0);
}

// A block of nr <= kColumns columns (run-time nr) for the chunked path.
template <typename T>
void AnyBlock(int nr, int rows, int k, const T* a, std::ptrdiff_t lda, const T* b, std::ptrdiff_t bs_r,
              std::ptrdiff_t bs_c, T* c, std::ptrdiff_t ldc, const Epilogue<T>& ep, int i0, int j0, const Chunk<T>& ch) {
  switch (nr) {
    case 8: Block<T, 8>(rows, k, a, lda, b, bs_r, bs_c, c, ldc, ep, i0, j0, ch); break;
    case 7: Block<T, 7>(rows, k, a, lda, b, bs_r, bs_c, c, ldc, ep, i0, j0, ch); break;
    case 6: Block<T, 6>(rows, k, a, lda, b, bs_r, bs_c, c, ldc, ep, i0, j0, ch); break;
    case 5: Block<T, 5>(rows, k, a, lda, b, bs_r, bs_c, c, ldc, ep, i0, j0, ch); break;
    case 4: Block<T, 4>(rows, k, a, lda, b, bs_r, bs_c, c, ldc, ep, i0, j0, ch); break;
    case 3: Block<T, 3>(rows, k, a, lda, b, bs_r, bs_c, c, ldc, ep, i0, j0, ch); break;
    case 2: Block<T, 2>(rows, k, a, lda, b, bs_r, bs_c, c, ldc, ep, i0, j0, ch); break;
    case 1: Block<T, 1>(rows, k, a, lda, b, bs_r, bs_c, c, ldc, ep, i0, j0, ch); break;
    default: break;
  }
}

// Long inner dimension (the weight gradients, k = the batch's samples): for each 2-vector row
// block, the columns in groups of kGroup and the inner dimension in chunks of kChunk, so that the
// block's rows of A for one chunk stay in the first-level cache while every column block of the
// group reads them (the unsplit kernel streamed all of A once per column block). The sums are
// the same chains as unsplit (Chunk), so the result is the same to the bit.
constexpr int kChunk = 64;
constexpr int kGroup = 64;

template <typename T>
void MultiplyChunked(int m, int n, int k, const T* a, std::ptrdiff_t lda, const T* b, std::ptrdiff_t bs_r,
                     std::ptrdiff_t bs_c, T* c, std::ptrdiff_t ldc, const Epilogue<T>& ep) {
  constexpr int L = V<T>::kLanes, MR = 2 * L, NR = kColumns;
  alignas(64) T partial[MR * kGroup];
  for (int i0 = 0; i0 < m; i0 += MR) {
    const int rows = Min(MR, m - i0);
    for (int g0 = 0; g0 < n; g0 += kGroup) {
      const int gn = Min(kGroup, n - g0);
      for (int p0 = 0; p0 < k; p0 += kChunk) {
        Chunk<T> ch;
        ch.first = p0 == 0;
        ch.last = p0 + kChunk >= k;
        const int kc = Min(kChunk, k - p0);
        for (int j = 0; j < gn; j += NR) {
          const int j0 = g0 + j;
          ch.partial = partial + j * MR;
          AnyBlock<T>(Min(NR, gn - j), rows, kc, a + i0 + p0 * lda, lda, b + p0 * bs_r + j0 * bs_c, bs_r, bs_c,
                      c + i0 + j0 * ldc, ldc, ep, i0, j0, ch);
        }
      }
    }
  }
}

}  // namespace

template <typename T>
void Multiply(int m, int n, int k, const T* a, std::ptrdiff_t lda, const T* b, std::ptrdiff_t b_row_step,
              std::ptrdiff_t b_col_step, T* c, std::ptrdiff_t ldc, const Epilogue<T>& ep) {
  constexpr int NR = kColumns;
  if (k > 2 * kChunk) return MultiplyChunked<T>(m, n, k, a, lda, b, b_row_step, b_col_step, c, ldc, ep);
  int j0 = 0;
  for (; j0 + NR <= n; j0 += NR)
    Columns<T, NR>(m, k, a, lda, b + j0 * b_col_step, b_row_step, b_col_step, c + j0 * ldc, ldc, ep, j0);
  const T* br = b + j0 * b_col_step;
  T* cr = c + j0 * ldc;
  switch (n - j0) {  // fewer than NR columns left
    case 7: Columns<T, 7>(m, k, a, lda, br, b_row_step, b_col_step, cr, ldc, ep, j0); break;
    case 6: Columns<T, 6>(m, k, a, lda, br, b_row_step, b_col_step, cr, ldc, ep, j0); break;
    case 5: Columns<T, 5>(m, k, a, lda, br, b_row_step, b_col_step, cr, ldc, ep, j0); break;
    case 4: Columns<T, 4>(m, k, a, lda, br, b_row_step, b_col_step, cr, ldc, ep, j0); break;
    case 3: Columns<T, 3>(m, k, a, lda, br, b_row_step, b_col_step, cr, ldc, ep, j0); break;
    case 2: Columns<T, 2>(m, k, a, lda, br, b_row_step, b_col_step, cr, ldc, ep, j0); break;
    case 1: Columns<T, 1>(m, k, a, lda, br, b_row_step, b_col_step, cr, ldc, ep, j0); break;
    default: break;
  }
}

template void Multiply<double>(int, int, int, const double*, std::ptrdiff_t, const double*, std::ptrdiff_t,
                               std::ptrdiff_t, double*, std::ptrdiff_t, const Epilogue<double>&);
template void Multiply<float>(int, int, int, const float*, std::ptrdiff_t, const float*, std::ptrdiff_t,
                              std::ptrdiff_t, float*, std::ptrdiff_t, const Epilogue<float>&);

}  // namespace wcs::policy::gemm::WCS_SIMD_NS
