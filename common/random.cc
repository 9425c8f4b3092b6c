#include "wcs/common/random.h"

// The draws' arithmetic. This file is compiled with -ffp-contract=off (channel/CMakeLists.txt):
// the scalar and the AVX-512 paths below perform the same IEEE operations in the same order
// (every multiply-add an explicit fma), so a stream's numbers are the same whichever path, build
// or batch length produced them, and the calls are out of line so that no caller's expression can
// be fused with their last multiply.

#include <cstring>

#if defined(__AVX512F__) && defined(__AVX512DQ__)
#include <immintrin.h>
#define WCS_RANDOM_AVX512 1
#endif

namespace wcs::random {
namespace detail {
namespace {

[[maybe_unused]] constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ULL;  // the SplitMix64 increment
constexpr double kAtanhSeries[12] = {1.0 / 3,  1.0 / 5,  1.0 / 7,  1.0 / 9,  1.0 / 11, 1.0 / 13,
                                     1.0 / 15, 1.0 / 17, 1.0 / 19, 1.0 / 21, 1.0 / 23, 1.0 / 25};
constexpr double kLn2Hi = 0x1.62e42fefa39efp-1;  // ln 2 = kLn2Hi + kLn2Lo to 106 bits
constexpr double kLn2Lo = 0x1.abc9e3b39803fp-56;
constexpr double kSinSeries[7] = {-1.0 / 6,         1.0 / 120,           -1.0 / 5040,
                                  1.0 / 362880,     -1.0 / 39916800,     1.0 / 6227020800.0,
                                  -1.0 / 1307674368000.0};
constexpr double kCosSeries[8] = {-1.0 / 2,         1.0 / 24,           -1.0 / 720,
                                  1.0 / 40320,      -1.0 / 3628800,     1.0 / 479001600,
                                  -1.0 / 87178291200.0, 1.0 / 20922789888000.0};
constexpr double kQuarterTurnPerUnit = 0x1.921fb54442d18p0 * 0x1.0p-51;  // (pi / 2) / 2^51

inline double UniformFrom(std::uint64_t w) { return (static_cast<double>(w >> 11) + 0.5) * 0x1.0p-53; }

// The polynomials by Estrin's scheme (a shorter dependency chain than Horner's: the draws are
// latency-bound), the same tree in the vector versions below.
inline double AtanhSeries(double z) {
  const double* c = kAtanhSeries;
  const double z2 = z * z, z4 = z2 * z2, z8 = z4 * z4;
  const double p03 = std::fma(std::fma(c[3], z, c[2]), z2, std::fma(c[1], z, c[0]));
  const double p47 = std::fma(std::fma(c[7], z, c[6]), z2, std::fma(c[5], z, c[4]));
  const double p811 = std::fma(std::fma(c[11], z, c[10]), z2, std::fma(c[9], z, c[8]));
  return std::fma(p811, z8, std::fma(p47, z4, p03));
}

inline double SinSeries(double z) {
  const double* c = kSinSeries;
  const double z2 = z * z, z4 = z2 * z2;
  const double p03 = std::fma(std::fma(c[3], z, c[2]), z2, std::fma(c[1], z, c[0]));
  const double p46 = std::fma(c[6], z2, std::fma(c[5], z, c[4]));
  return std::fma(p46, z4, p03);
}

inline double CosSeries(double z) {
  const double* c = kCosSeries;
  const double z2 = z * z, z4 = z2 * z2;
  const double p03 = std::fma(std::fma(c[3], z, c[2]), z2, std::fma(c[1], z, c[0]));
  const double p47 = std::fma(std::fma(c[7], z, c[6]), z2, std::fma(c[5], z, c[4]));
  return std::fma(p47, z4, p03);
}

}  // namespace

double Log(double u) {
  std::uint64_t bits;
  std::memcpy(&bits, &u, sizeof bits);
  const std::uint64_t top = (bits >> 51) & 1;  // mantissa >= 1.5: halve it, raise the exponent
  const std::int64_t exponent = static_cast<std::int64_t>((bits >> 52) & 0x7ff) - 1023 + static_cast<std::int64_t>(top);
  const std::uint64_t mbits = (bits & 0x000fffffffffffffULL) | ((1023 - top) << 52);
  double m;
  std::memcpy(&m, &mbits, sizeof m);
  const double e = static_cast<double>(exponent);
  const double f = m - 1.0;
  const double s = f / (2.0 + f);
  const double z = s * s;
  const double t = z * AtanhSeries(z);
  const double log1p = 2.0 * std::fma(s, t, s);  // 2 (s + s^3 / 3 + s^5 / 5 + ...)
  return std::fma(e, kLn2Hi, std::fma(e, kLn2Lo, log1p));
}

void BoxMuller(std::uint64_t a, std::uint64_t b, double* z0, double* z1) {
  const double r = std::sqrt(-2.0 * Log(UniformFrom(a)));
  const std::int64_t k = static_cast<std::int64_t>(b >> 11);
  const std::int64_t n = (k + (std::int64_t{1} << 50)) >> 51;  // nearest quarter turn, 0..4
  const double phi = static_cast<double>(k - (n << 51)) * kQuarterTurnPerUnit;
  const double z = phi * phi;
  const double pz = phi * z;
  const double sn = std::fma(pz, SinSeries(z), phi);
  const double cs = std::fma(z, CosSeries(z), 1.0);
  // n quarter turns: (cos, sin) of phi -> (-sin, cos) per turn.
  const int q = static_cast<int>(n & 3);
  const double c = q == 0 ? cs : q == 1 ? -sn : q == 2 ? -cs : sn;
  const double s = q == 0 ? sn : q == 1 ? cs : q == 2 ? -sn : -cs;
  *z0 = r * c;
  *z1 = r * s;
}

#ifdef WCS_RANDOM_AVX512
namespace {

// The SplitMix64 finaliser of eight counters (RandomStream::NextU64 without the increment).
inline __m512i Finalise(__m512i z) {
  z = _mm512_mullo_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 30)), _mm512_set1_epi64(static_cast<long long>(0xbf58476d1ce4e5b9ULL)));
  z = _mm512_mullo_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 27)), _mm512_set1_epi64(static_cast<long long>(0x94d049bb133111ebULL)));
  return _mm512_xor_si512(z, _mm512_srli_epi64(z, 31));
}

// The words at counter state + offsets[j].
inline __m512i Words(std::uint64_t state, __m512i offsets) {
  return Finalise(_mm512_add_epi64(_mm512_set1_epi64(static_cast<long long>(state)), offsets));
}

// The words `k` increments past eight streams' counters `states`.
inline __m512i WordsAt(__m512i states, std::uint64_t k) {
  return Finalise(_mm512_add_epi64(states, _mm512_set1_epi64(static_cast<long long>(k * kGolden))));
}

inline __m512i Offsets(std::uint64_t first, std::uint64_t step) {
  alignas(64) std::uint64_t o[8];
  for (int j = 0; j < 8; ++j) o[j] = (first + step * j) * kGolden;
  return _mm512_load_si512(o);
}

inline __m512d Neg(__m512d x) { return _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(x), _mm512_set1_epi64(static_cast<long long>(0x8000000000000000ULL)))); }

inline __m512d Fma(__m512d a, __m512d b, __m512d c) { return _mm512_fmadd_pd(a, b, c); }
inline __m512d Mul(__m512d a, __m512d b) { return _mm512_mul_pd(a, b); }
inline __m512d C(double c) { return _mm512_set1_pd(c); }

inline __m512d AtanhSeries8(__m512d z) {
  const double* c = kAtanhSeries;
  const __m512d z2 = Mul(z, z), z4 = Mul(z2, z2), z8 = Mul(z4, z4);
  const __m512d p03 = Fma(Fma(C(c[3]), z, C(c[2])), z2, Fma(C(c[1]), z, C(c[0])));
  const __m512d p47 = Fma(Fma(C(c[7]), z, C(c[6])), z2, Fma(C(c[5]), z, C(c[4])));
  const __m512d p811 = Fma(Fma(C(c[11]), z, C(c[10])), z2, Fma(C(c[9]), z, C(c[8])));
  return Fma(p811, z8, Fma(p47, z4, p03));
}

inline __m512d SinSeries8(__m512d z) {
  const double* c = kSinSeries;
  const __m512d z2 = Mul(z, z), z4 = Mul(z2, z2);
  const __m512d p03 = Fma(Fma(C(c[3]), z, C(c[2])), z2, Fma(C(c[1]), z, C(c[0])));
  const __m512d p46 = Fma(C(c[6]), z2, Fma(C(c[5]), z, C(c[4])));
  return Fma(p46, z4, p03);
}

inline __m512d CosSeries8(__m512d z) {
  const double* c = kCosSeries;
  const __m512d z2 = Mul(z, z), z4 = Mul(z2, z2);
  const __m512d p03 = Fma(Fma(C(c[3]), z, C(c[2])), z2, Fma(C(c[1]), z, C(c[0])));
  const __m512d p47 = Fma(Fma(C(c[7]), z, C(c[6])), z2, Fma(C(c[5]), z, C(c[4])));
  return Fma(p47, z4, p03);
}

inline __m512d Uniform8(__m512i w) {
  return _mm512_mul_pd(_mm512_add_pd(_mm512_cvtepu64_pd(_mm512_srli_epi64(w, 11)), _mm512_set1_pd(0.5)), _mm512_set1_pd(0x1.0p-53));
}

inline __m512d Log8(__m512d u) {
  const __m512i bits = _mm512_castpd_si512(u);
  const __m512i one = _mm512_set1_epi64(1);
  const __m512i top = _mm512_and_si512(_mm512_srli_epi64(bits, 51), one);
  const __m512i exponent = _mm512_add_epi64(
      _mm512_sub_epi64(_mm512_and_si512(_mm512_srli_epi64(bits, 52), _mm512_set1_epi64(0x7ff)), _mm512_set1_epi64(1023)), top);
  const __m512i mbits = _mm512_or_si512(_mm512_and_si512(bits, _mm512_set1_epi64(0x000fffffffffffffLL)),
                                        _mm512_slli_epi64(_mm512_sub_epi64(_mm512_set1_epi64(1023), top), 52));
  const __m512d m = _mm512_castsi512_pd(mbits);
  const __m512d e = _mm512_cvtepi64_pd(exponent);
  const __m512d f = _mm512_sub_pd(m, _mm512_set1_pd(1.0));
  const __m512d s = _mm512_div_pd(f, _mm512_add_pd(_mm512_set1_pd(2.0), f));
  const __m512d z = _mm512_mul_pd(s, s);
  const __m512d t = _mm512_mul_pd(z, AtanhSeries8(z));
  const __m512d log1p = _mm512_mul_pd(_mm512_set1_pd(2.0), _mm512_fmadd_pd(s, t, s));
  return _mm512_fmadd_pd(e, _mm512_set1_pd(kLn2Hi), _mm512_fmadd_pd(e, _mm512_set1_pd(kLn2Lo), log1p));
}

// Eight Box-Muller pairs (detail::BoxMuller lane by lane): z0 = r cos, z1 = r sin.
inline void BoxMuller8(__m512i a, __m512i b, __m512d* z0, __m512d* z1) {
  const __m512d r = _mm512_sqrt_pd(_mm512_mul_pd(_mm512_set1_pd(-2.0), Log8(Uniform8(a))));
  const __m512i k = _mm512_srli_epi64(b, 11);
  const __m512i n = _mm512_srli_epi64(_mm512_add_epi64(k, _mm512_set1_epi64(std::int64_t{1} << 50)), 51);
  const __m512d phi = _mm512_mul_pd(_mm512_cvtepi64_pd(_mm512_sub_epi64(k, _mm512_slli_epi64(n, 51))),
                                    _mm512_set1_pd(kQuarterTurnPerUnit));
  const __m512d z = _mm512_mul_pd(phi, phi);
  const __m512d sn = _mm512_fmadd_pd(_mm512_mul_pd(phi, z), SinSeries8(z), phi);
  const __m512d cs = _mm512_fmadd_pd(z, CosSeries8(z), _mm512_set1_pd(1.0));
  const __m512i q = _mm512_and_si512(n, _mm512_set1_epi64(3));
  const __mmask8 q1 = _mm512_cmpeq_epi64_mask(q, _mm512_set1_epi64(1));
  const __mmask8 q2 = _mm512_cmpeq_epi64_mask(q, _mm512_set1_epi64(2));
  const __mmask8 q3 = _mm512_cmpeq_epi64_mask(q, _mm512_set1_epi64(3));
  __m512d c = cs, s = sn;
  c = _mm512_mask_mov_pd(c, q1, Neg(sn));
  c = _mm512_mask_mov_pd(c, q2, Neg(cs));
  c = _mm512_mask_mov_pd(c, q3, sn);
  s = _mm512_mask_mov_pd(s, q1, cs);
  s = _mm512_mask_mov_pd(s, q2, Neg(sn));
  s = _mm512_mask_mov_pd(s, q3, Neg(cs));
  *z0 = _mm512_mul_pd(r, c);
  *z1 = _mm512_mul_pd(r, s);
}

// Pairs interleaved as a stream returns them: (z0, z1) of pair 0, then of pair 1, ...
inline void Interleave(__m512d z0, __m512d z1, __m512d* lo, __m512d* hi) {
  *lo = _mm512_permutex2var_pd(z0, _mm512_set_epi64(11, 3, 10, 2, 9, 1, 8, 0), z1);
  *hi = _mm512_permutex2var_pd(z0, _mm512_set_epi64(15, 7, 14, 6, 13, 5, 12, 4), z1);
}

// Counters of eight fresh streams RandomStream(keys[e], step), lanes past `lanes` zero.
inline __m512i StreamStates(const EpisodeKey* keys, std::uint64_t step, int lanes) {
  static_assert(sizeof(EpisodeKey) == sizeof(std::uint64_t), "EpisodeKey must be one word");
  const __mmask8 mask = static_cast<__mmask8>((1u << lanes) - 1u);
  const __m512i key = _mm512_maskz_loadu_epi64(mask, keys);
  const __m512i x = _mm512_xor_si512(key, _mm512_set1_epi64(static_cast<long long>(step)));
  return Finalise(_mm512_add_epi64(x, _mm512_set1_epi64(static_cast<long long>(kGolden))));  // Mix64
}

}  // namespace
#endif

}  // namespace detail

double RandomStream::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const std::uint64_t a = NextU64();
  const std::uint64_t b = NextU64();
  double z0;
  detail::BoxMuller(a, b, &z0, &spare_);
  has_spare_ = true;
  return z0;
}

double RandomStream::Exponential() { return -detail::Log(Uniform()); }

void RandomStream::Normals(double* out, int n) {
  int i = 0;
  if (n > 0 && has_spare_) {
    out[i++] = spare_;
    has_spare_ = false;
  }
#ifdef WCS_RANDOM_AVX512
  using namespace detail;
  // Pair j of a block takes words 2j + 1 and 2j + 2 past the counter.
  const __m512i odd = Offsets(1, 2), even = Offsets(2, 2);
  while (i < n) {
    const int left = n - i;
    __m512d z0, z1, lo, hi;
    BoxMuller8(Words(state_, odd), Words(state_, even), &z0, &z1);
    Interleave(z0, z1, &lo, &hi);
    if (left >= 16) {
      _mm512_storeu_pd(out + i, lo);
      _mm512_storeu_pd(out + i + 8, hi);
      state_ += 16 * kGolden;
      i += 16;
      continue;
    }
    alignas(64) double buf[16];
    _mm512_store_pd(buf, lo);
    _mm512_store_pd(buf + 8, hi);
    const int pairs = (left + 1) / 2;
    std::memcpy(out + i, buf, sizeof(double) * left);
    state_ += 2 * static_cast<std::uint64_t>(pairs) * kGolden;
    if (left % 2 == 1) {
      spare_ = buf[left];
      has_spare_ = true;
    }
    i = n;
  }
#else
  for (; i < n; ++i) out[i] = Normal();
#endif
}

void RandomStream::Exponentials(double* out, int n) {
#ifdef WCS_RANDOM_AVX512
  using namespace detail;
  const __m512i offsets = Offsets(1, 1);
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    _mm512_storeu_pd(out + i, Neg(Log8(Uniform8(Words(state_, offsets)))));
    state_ += 8 * kGolden;
  }
  if (i < n) {
    const int left = n - i;
    _mm512_mask_storeu_pd(out + i, static_cast<__mmask8>((1u << left) - 1u), Neg(Log8(Uniform8(Words(state_, offsets)))));
    state_ += static_cast<std::uint64_t>(left) * kGolden;
  }
#else
  for (int i = 0; i < n; ++i) out[i] = Exponential();
#endif
}

// Many streams of one step: eight streams per vector, one lane each, so a stream's few draws do
// not leave lanes empty; pair j of every stream is one vector operation.
void Normals(const EpisodeKey* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride) {
#ifdef WCS_RANDOM_AVX512
  using namespace detail;
  if (n < 4 || len > 64) {  // few streams or long ones: vectorise within each stream instead
    for (int e = 0; e < n; ++e) RandomStream(keys[e], step).Normals(out + e * stride, len);
    return;
  }
  const int pairs = (len + 1) / 2;
  alignas(64) double buf[16];
  for (int e0 = 0; e0 < n; e0 += 8) {
    const int lanes = n - e0 < 8 ? n - e0 : 8;
    const __m512i states = StreamStates(keys + e0, step, lanes);
    double* base = out + e0 * stride;
    for (int j = 0; j < pairs; ++j) {
      __m512d z0, z1;
      BoxMuller8(WordsAt(states, 2 * static_cast<std::uint64_t>(j) + 1), WordsAt(states, 2 * static_cast<std::uint64_t>(j) + 2), &z0, &z1);
      _mm512_store_pd(buf, z0);
      _mm512_store_pd(buf + 8, z1);
      for (int l = 0; l < lanes; ++l) base[l * stride + 2 * j] = buf[l];
      if (2 * j + 1 < len)
        for (int l = 0; l < lanes; ++l) base[l * stride + 2 * j + 1] = buf[8 + l];
    }
  }
#else
  for (int e = 0; e < n; ++e) RandomStream(keys[e], step).Normals(out + e * stride, len);
#endif
}

void Exponentials(const EpisodeKey* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride) {
#ifdef WCS_RANDOM_AVX512
  using namespace detail;
  if (n < 4 || len > 64) {
    for (int e = 0; e < n; ++e) RandomStream(keys[e], step).Exponentials(out + e * stride, len);
    return;
  }
  constexpr int kBlock = 16;  // draws per stream computed before they are stored
  alignas(64) double buf[kBlock * 8];
  for (int e0 = 0; e0 < n; e0 += 8) {
    const int lanes = n - e0 < 8 ? n - e0 : 8;
    const __m512i states = StreamStates(keys + e0, step, lanes);
    double* base = out + e0 * stride;
    for (int j0 = 0; j0 < len; j0 += kBlock) {
      const int cnt = len - j0 < kBlock ? len - j0 : kBlock;
      // Independent vector blocks first (they overlap in the out-of-order window), then the
      // transposed stores.
      for (int j = 0; j < cnt; ++j)
        _mm512_store_pd(buf + 8 * j, Neg(Log8(Uniform8(WordsAt(states, static_cast<std::uint64_t>(j0 + j) + 1)))));
      for (int l = 0; l < lanes; ++l)
        for (int j = 0; j < cnt; ++j) base[l * stride + j0 + j] = buf[8 * j + l];
    }
  }
#else
  for (int e = 0; e < n; ++e) RandomStream(keys[e], step).Exponentials(out + e * stride, len);
#endif
}

}  // namespace wcs::random
