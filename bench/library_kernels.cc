// SLEEF and Random123 over arrays (bench/library_kernels.h), compiled once per target.

#include "bench/library_kernels.h"

#include <immintrin.h>
#include <sleef.h>

#include <Random123/philox.h>

#ifndef WCS_SIMD_NS
#error "bench/library_kernels.cc is compiled per target by wcs_simd_kernels (CMakeLists.txt)"
#endif

namespace wcs::bench::library::WCS_SIMD_NS {

#if defined(__AVX512F__)
constexpr int kLanes = 8;
using D = __m512d;
inline D Load(const double* p) { return _mm512_loadu_pd(p); }
inline void Store(double* p, D v) { _mm512_storeu_pd(p, v); }
inline D Log10(D x) { return Sleef_logd8_u10avx512f(x); }
inline D Log35(D x) { return Sleef_logd8_u35avx512f(x); }
inline void SinCosPi(D x, D* s, D* c) {
  const Sleef___m512d_2 r = Sleef_sincospid8_u35avx512f(x);
  *s = r.x;
  *c = r.y;
}
// 2 (b >> 11) / 2^53 exactly: the word's top 53 bits as a double, times 2^-52.
inline D Turns(const std::uint64_t* b) {
  return _mm512_mul_pd(_mm512_cvtepu64_pd(_mm512_srli_epi64(_mm512_loadu_si512(b), 11)), _mm512_set1_pd(0x1.0p-52));
}
#else
constexpr int kLanes = 4;
using D = __m256d;
inline D Load(const double* p) { return _mm256_loadu_pd(p); }
inline void Store(double* p, D v) { _mm256_storeu_pd(p, v); }
inline D Log10(D x) { return Sleef_logd4_u10avx2(x); }
inline D Log35(D x) { return Sleef_logd4_u35avx2(x); }
inline void SinCosPi(D x, D* s, D* c) {
  const Sleef___m256d_2 r = Sleef_sincospid4_u35avx2(x);
  *s = r.x;
  *c = r.y;
}
inline D Turns(const std::uint64_t* b) {  // the 53-bit conversion as common/random_kernels.cc does it
  const __m256i a = _mm256_srli_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(b)), 11);
  const __m256d two52 = _mm256_set1_pd(0x1.0p52);
  const __m256i bits = _mm256_set1_epi64x(0x4330000000000000LL);
  const __m256d hi = _mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(_mm256_srli_epi64(a, 32), bits)), two52);
  const __m256d lo = _mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(_mm256_and_si256(a, _mm256_set1_epi64x(0xffffffffLL)), bits)), two52);
  return _mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(hi, _mm256_set1_pd(0x1.0p32)), lo), _mm256_set1_pd(0x1.0p-52));
}
#endif

void SleefLogs(const double* u, double* out, int n, bool u10) {
  int i = 0;  // (the benchmarks' lengths are multiples of kLanes; the rest by scalar SLEEF)
  if (u10) {
    for (; i + kLanes <= n; i += kLanes) Store(out + i, Log10(Load(u + i)));
  } else {
    for (; i + kLanes <= n; i += kLanes) Store(out + i, Log35(Load(u + i)));
  }
  for (; i < n; ++i) out[i] = u10 ? Sleef_log_u10(u[i]) : Sleef_log_u35(u[i]);
}

void SleefUnitCircle(const std::uint64_t* b, double* c, double* s, int n) {
  for (int i = 0; i + kLanes <= n; i += kLanes) {
    D sv, cv;
    SinCosPi(Turns(b + i), &sv, &cv);
    Store(c + i, cv);
    Store(s + i, sv);
  }
}

void PhiloxWords(std::uint64_t key, std::uint64_t first, std::uint64_t* out, int n) {
  const philox4x32_key_t k = {{static_cast<std::uint32_t>(key), static_cast<std::uint32_t>(key >> 32)}};
  for (int i = 0; i + 2 <= n; i += 2) {
    const std::uint64_t ctr = first + static_cast<std::uint64_t>(i / 2);
    const philox4x32_ctr_t c = {{static_cast<std::uint32_t>(ctr), static_cast<std::uint32_t>(ctr >> 32), 0, 0}};
    const philox4x32_ctr_t r = philox4x32_R(10, c, k);
    out[i] = (static_cast<std::uint64_t>(r.v[1]) << 32) | r.v[0];
    out[i + 1] = (static_cast<std::uint64_t>(r.v[3]) << 32) | r.v[2];
  }
}

}  // namespace wcs::bench::library::WCS_SIMD_NS
