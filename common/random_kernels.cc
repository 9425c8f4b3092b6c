// The vector kernels of the random draws (common/random_kernels.h). Compiled once per target by
// wcs_simd_kernels (CMakeLists.txt) with -ffp-contract=off: every multiply-add below is an
// explicit fma, as in detail::Log and detail::BoxMuller (common/random.cc), and nothing else may
// be fused. No out-of-line library templates (their instantiations would be shared by the
// targets' objects under one name).
//
// The algorithm is written once over a target's lane operations (struct Ops): AVX-512 has them
// natively; AVX2 builds the 64-bit multiply from 32-bit ones and the integer-to-double
// conversions from exponent tricks, all exact, so its lanes round as the scalar code does.

#include <immintrin.h>

#include <cstdint>
#include <cstring>

#include "common/random_kernels.h"

#ifndef WCS_SIMD_NS
#error "common/random_kernels.cc is compiled per target by wcs_simd_kernels (CMakeLists.txt)"
#endif

namespace wcs::random::kernels::WCS_SIMD_NS {

namespace {

constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ULL;  // the SplitMix64 increment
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

#if defined(__AVX512F__) && defined(__AVX512DQ__)
struct Ops {
  using I = __m512i;
  using D = __m512d;
  static constexpr int kLanes = 8;
  static I Set1(std::uint64_t x) { return _mm512_set1_epi64(static_cast<long long>(x)); }
  static I Load(const std::uint64_t* p) { return _mm512_loadu_si512(p); }
  static I LoadFirst(const std::uint64_t* p, int lanes) {
    return _mm512_maskz_loadu_epi64(static_cast<__mmask8>((1u << lanes) - 1u), p);
  }
  static I Add(I a, I b) { return _mm512_add_epi64(a, b); }
  static I Sub(I a, I b) { return _mm512_sub_epi64(a, b); }
  static I Xor(I a, I b) { return _mm512_xor_si512(a, b); }
  static I And(I a, I b) { return _mm512_and_si512(a, b); }
  static I Or(I a, I b) { return _mm512_or_si512(a, b); }
  template <int S> static I Srl(I a) { return _mm512_srli_epi64(a, S); }
  template <int S> static I Sll(I a) { return _mm512_slli_epi64(a, S); }
  static I MulLo(I a, I b) { return _mm512_mullo_epi64(a, b); }
  static D U53ToDouble(I a) { return _mm512_cvtepu64_pd(a); }         // a < 2^53
  static D SmallToDouble(I a) { return _mm512_cvtepi64_pd(a); }       // |a| < 2^51
  static D AsDouble(I a) { return _mm512_castsi512_pd(a); }
  static I AsInt(D a) { return _mm512_castpd_si512(a); }
  static D C(double c) { return _mm512_set1_pd(c); }
  static D Add(D a, D b) { return _mm512_add_pd(a, b); }
  static D Sub(D a, D b) { return _mm512_sub_pd(a, b); }
  static D Mul(D a, D b) { return _mm512_mul_pd(a, b); }
  static D Div(D a, D b) { return _mm512_div_pd(a, b); }
  static D Sqrt(D a) { return _mm512_sqrt_pd(a); }
  static D Fma(D a, D b, D c) { return _mm512_fmadd_pd(a, b, c); }
  // a where q == v, else b.
  static D SelectEq(I q, std::uint64_t v, D a, D b) { return _mm512_mask_mov_pd(b, _mm512_cmpeq_epi64_mask(q, Set1(v)), a); }
  static void Store(double* p, D v) { _mm512_storeu_pd(p, v); }
  static void StoreI(std::uint64_t* p, I v) { _mm512_storeu_si512(p, v); }
  static D LoadD(const double* p) { return _mm512_loadu_pd(p); }
  static D LoadFirstD(const double* p, int lanes) { return _mm512_maskz_loadu_pd(static_cast<__mmask8>((1u << lanes) - 1u), p); }
  static void StoreFirst(double* p, D v, int lanes) { _mm512_mask_storeu_pd(p, static_cast<__mmask8>((1u << lanes) - 1u), v); }
  // Pairs interleaved as a stream returns them: (z0, z1) of lane 0, then of lane 1, ...
  static void Interleave(D z0, D z1, D* lo, D* hi) {
    *lo = _mm512_permutex2var_pd(z0, _mm512_set_epi64(11, 3, 10, 2, 9, 1, 8, 0), z1);
    *hi = _mm512_permutex2var_pd(z0, _mm512_set_epi64(15, 7, 14, 6, 13, 5, 12, 4), z1);
  }
};
#elif defined(__AVX2__) && defined(__FMA__)
struct Ops {
  using I = __m256i;
  using D = __m256d;
  static constexpr int kLanes = 4;
  static I Set1(std::uint64_t x) { return _mm256_set1_epi64x(static_cast<long long>(x)); }
  static I Load(const std::uint64_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); }
  static I FirstLanes(int lanes) { return _mm256_cmpgt_epi64(_mm256_set1_epi64x(lanes), _mm256_setr_epi64x(0, 1, 2, 3)); }
  static I LoadFirst(const std::uint64_t* p, int lanes) {
    return _mm256_maskload_epi64(reinterpret_cast<const long long*>(p), FirstLanes(lanes));
  }
  static I Add(I a, I b) { return _mm256_add_epi64(a, b); }
  static I Sub(I a, I b) { return _mm256_sub_epi64(a, b); }
  static I Xor(I a, I b) { return _mm256_xor_si256(a, b); }
  static I And(I a, I b) { return _mm256_and_si256(a, b); }
  static I Or(I a, I b) { return _mm256_or_si256(a, b); }
  template <int S> static I Srl(I a) { return _mm256_srli_epi64(a, S); }
  template <int S> static I Sll(I a) { return _mm256_slli_epi64(a, S); }
  // a b mod 2^64 from 32 x 32 -> 64-bit products: lo lo + (hi lo + lo hi) 2^32.
  static I MulLo(I a, I b) {
    const I lolo = _mm256_mul_epu32(a, b);
    const I cross = _mm256_add_epi64(_mm256_mul_epu32(_mm256_srli_epi64(a, 32), b), _mm256_mul_epu32(a, _mm256_srli_epi64(b, 32)));
    return _mm256_add_epi64(lolo, _mm256_slli_epi64(cross, 32));
  }
  // Exact: 2^32 hi + lo with both halves converted by the 2^52 exponent trick (x | 2^52's bits is
  // the double 2^52 + x for x < 2^52); the sum is an integer below 2^53, so it is not rounded.
  static D U53ToDouble(I a) {
    const D two52 = _mm256_set1_pd(0x1.0p52);
    const I bits = _mm256_set1_epi64x(0x4330000000000000LL);
    const D hi = _mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(_mm256_srli_epi64(a, 32), bits)), two52);
    const D lo = _mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(_mm256_and_si256(a, _mm256_set1_epi64x(0xffffffffLL)), bits)), two52);
    return _mm256_add_pd(_mm256_mul_pd(hi, _mm256_set1_pd(0x1.0p32)), lo);
  }
  // Exact for |a| < 2^51: the bits of 2^52 + 2^51 plus a are the double 2^52 + 2^51 + a.
  static D SmallToDouble(I a) {
    const D magic = _mm256_set1_pd(0x1.8p52);
    return _mm256_sub_pd(_mm256_castsi256_pd(_mm256_add_epi64(a, _mm256_castpd_si256(magic))), magic);
  }
  static D AsDouble(I a) { return _mm256_castsi256_pd(a); }
  static I AsInt(D a) { return _mm256_castpd_si256(a); }
  static D C(double c) { return _mm256_set1_pd(c); }
  static D Add(D a, D b) { return _mm256_add_pd(a, b); }
  static D Sub(D a, D b) { return _mm256_sub_pd(a, b); }
  static D Mul(D a, D b) { return _mm256_mul_pd(a, b); }
  static D Div(D a, D b) { return _mm256_div_pd(a, b); }
  static D Sqrt(D a) { return _mm256_sqrt_pd(a); }
  static D Fma(D a, D b, D c) { return _mm256_fmadd_pd(a, b, c); }
  static D SelectEq(I q, std::uint64_t v, D a, D b) { return _mm256_blendv_pd(b, a, _mm256_castsi256_pd(_mm256_cmpeq_epi64(q, Set1(v)))); }
  static void Store(double* p, D v) { _mm256_storeu_pd(p, v); }
  static void StoreI(std::uint64_t* p, I v) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v); }
  static D LoadD(const double* p) { return _mm256_loadu_pd(p); }
  static D LoadFirstD(const double* p, int lanes) { return _mm256_maskload_pd(p, FirstLanes(lanes)); }
  static void StoreFirst(double* p, D v, int lanes) { _mm256_maskstore_pd(p, FirstLanes(lanes), v); }
  static void Interleave(D z0, D z1, D* lo, D* hi) {
    const D a = _mm256_unpacklo_pd(z0, z1), b = _mm256_unpackhi_pd(z0, z1);  // (0, 2) and (1, 3) pairs
    *lo = _mm256_permute2f128_pd(a, b, 0x20);
    *hi = _mm256_permute2f128_pd(a, b, 0x31);
  }
};
#else
#error "common/random_kernels.cc: the target has neither AVX-512 F + DQ nor AVX2 + FMA"
#endif

using I = Ops::I;
using D = Ops::D;
constexpr int kLanes = Ops::kLanes;

inline std::uint64_t Mix64(std::uint64_t z) {  // wcs::random::Mix64
  z += kGolden;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The SplitMix64 finaliser of kLanes counters (RandomStream::NextU64 without the increment).
inline I Finalise(I z) {
  z = Ops::MulLo(Ops::Xor(z, Ops::Srl<30>(z)), Ops::Set1(0xbf58476d1ce4e5b9ULL));
  z = Ops::MulLo(Ops::Xor(z, Ops::Srl<27>(z)), Ops::Set1(0x94d049bb133111ebULL));
  return Ops::Xor(z, Ops::Srl<31>(z));
}

// The words at counter state + offsets[j].
inline I Words(std::uint64_t state, I offsets) { return Finalise(Ops::Add(Ops::Set1(state), offsets)); }

// The words `k` increments past kLanes streams' counters `states`.
inline I WordsAt(I states, std::uint64_t k) { return Finalise(Ops::Add(states, Ops::Set1(k * kGolden))); }

inline I Offsets(std::uint64_t first, std::uint64_t step) {
  std::uint64_t o[kLanes];
  for (int j = 0; j < kLanes; ++j) o[j] = (first + step * j) * kGolden;
  return Ops::Load(o);
}

inline D Neg(D x) { return Ops::AsDouble(Ops::Xor(Ops::AsInt(x), Ops::Set1(0x8000000000000000ULL))); }

inline D AtanhSeriesV(D z) {
  const double* c = kAtanhSeries;
  using O = Ops;
  const D z2 = O::Mul(z, z), z4 = O::Mul(z2, z2), z8 = O::Mul(z4, z4);
  const D p03 = O::Fma(O::Fma(O::C(c[3]), z, O::C(c[2])), z2, O::Fma(O::C(c[1]), z, O::C(c[0])));
  const D p47 = O::Fma(O::Fma(O::C(c[7]), z, O::C(c[6])), z2, O::Fma(O::C(c[5]), z, O::C(c[4])));
  const D p811 = O::Fma(O::Fma(O::C(c[11]), z, O::C(c[10])), z2, O::Fma(O::C(c[9]), z, O::C(c[8])));
  return O::Fma(p811, z8, O::Fma(p47, z4, p03));
}

inline D SinSeriesV(D z) {
  const double* c = kSinSeries;
  using O = Ops;
  const D z2 = O::Mul(z, z), z4 = O::Mul(z2, z2);
  const D p03 = O::Fma(O::Fma(O::C(c[3]), z, O::C(c[2])), z2, O::Fma(O::C(c[1]), z, O::C(c[0])));
  const D p46 = O::Fma(O::C(c[6]), z2, O::Fma(O::C(c[5]), z, O::C(c[4])));
  return O::Fma(p46, z4, p03);
}

inline D CosSeriesV(D z) {
  const double* c = kCosSeries;
  using O = Ops;
  const D z2 = O::Mul(z, z), z4 = O::Mul(z2, z2);
  const D p03 = O::Fma(O::Fma(O::C(c[3]), z, O::C(c[2])), z2, O::Fma(O::C(c[1]), z, O::C(c[0])));
  const D p47 = O::Fma(O::Fma(O::C(c[7]), z, O::C(c[6])), z2, O::Fma(O::C(c[5]), z, O::C(c[4])));
  return O::Fma(p47, z4, p03);
}

inline D UniformV(I w) { return Ops::Mul(Ops::Add(Ops::U53ToDouble(Ops::Srl<11>(w)), Ops::C(0.5)), Ops::C(0x1.0p-53)); }

inline D LogV(D u) {
  using O = Ops;
  const I bits = O::AsInt(u);
  const I top = O::And(O::Srl<51>(bits), O::Set1(1));
  const I exponent = O::Add(O::Sub(O::And(O::Srl<52>(bits), O::Set1(0x7ff)), O::Set1(1023)), top);
  const I mbits = O::Or(O::And(bits, O::Set1(0x000fffffffffffffULL)), O::Sll<52>(O::Sub(O::Set1(1023), top)));
  const D m = O::AsDouble(mbits);
  const D e = O::SmallToDouble(exponent);
  const D f = O::Sub(m, O::C(1.0));
  const D s = O::Div(f, O::Add(O::C(2.0), f));
  const D z = O::Mul(s, s);
  const D t = O::Mul(z, AtanhSeriesV(z));
  const D log1p = O::Mul(O::C(2.0), O::Fma(s, t, s));
  return O::Fma(e, O::C(kLn2Hi), O::Fma(e, O::C(kLn2Lo), log1p));
}

// cos and sin of the angle 2 pi (b >> 11) / 2^53, as detail::BoxMuller forms them.
inline void UnitCircleV(I b, D* cos_out, D* sin_out) {
  using O = Ops;
  const I k = O::Srl<11>(b);
  const I n = O::Srl<51>(O::Add(k, O::Set1(std::uint64_t{1} << 50)));
  const D phi = O::Mul(O::SmallToDouble(O::Sub(k, O::Sll<51>(n))), O::C(kQuarterTurnPerUnit));
  const D z = O::Mul(phi, phi);
  const D sn = O::Fma(O::Mul(phi, z), SinSeriesV(z), phi);
  const D cs = O::Fma(z, CosSeriesV(z), O::C(1.0));
  const I q = O::And(n, O::Set1(3));
  D c = cs, s = sn;
  c = O::SelectEq(q, 1, Neg(sn), c);
  c = O::SelectEq(q, 2, Neg(cs), c);
  c = O::SelectEq(q, 3, sn, c);
  s = O::SelectEq(q, 1, cs, s);
  s = O::SelectEq(q, 2, Neg(sn), s);
  s = O::SelectEq(q, 3, Neg(cs), s);
  *cos_out = c;
  *sin_out = s;
}

// kLanes Box-Muller pairs (detail::BoxMuller lane by lane): z0 = r cos, z1 = r sin.
inline void BoxMullerV(I a, I b, D* z0, D* z1) {
  const D r = Ops::Sqrt(Ops::Mul(Ops::C(-2.0), LogV(UniformV(a))));
  D c, s;
  UnitCircleV(b, &c, &s);
  *z0 = Ops::Mul(r, c);
  *z1 = Ops::Mul(r, s);
}

// Counters of kLanes fresh streams RandomStream(keys[e], step), lanes past `lanes` zero.
inline I StreamStates(const std::uint64_t* keys, std::uint64_t step, int lanes) {
  const I x = Ops::Xor(Ops::LoadFirst(keys, lanes), Ops::Set1(step));
  return Finalise(Ops::Add(x, Ops::Set1(kGolden)));  // Mix64
}

}  // namespace

void StreamNormals(std::uint64_t* state, double* out, int n, double* spare, bool* has_spare) {
  constexpr int kBlock = 2 * kLanes;  // draws per vector pair
  // Pair j of a block takes words 2j + 1 and 2j + 2 past the counter.
  const I odd = Offsets(1, 2), even = Offsets(2, 2);
  int i = 0;
  while (i < n) {
    const int left = n - i;
    D z0, z1, lo, hi;
    BoxMullerV(Words(*state, odd), Words(*state, even), &z0, &z1);
    Ops::Interleave(z0, z1, &lo, &hi);
    if (left >= kBlock) {
      Ops::Store(out + i, lo);
      Ops::Store(out + i + kLanes, hi);
      *state += kBlock * kGolden;
      i += kBlock;
      continue;
    }
    double buf[kBlock];
    Ops::Store(buf, lo);
    Ops::Store(buf + kLanes, hi);
    const int pairs = (left + 1) / 2;
    std::memcpy(out + i, buf, sizeof(double) * left);
    *state += 2 * static_cast<std::uint64_t>(pairs) * kGolden;
    if (left % 2 == 1) {
      *spare = buf[left];
      *has_spare = true;
    }
    i = n;
  }
}

void StreamExponentials(std::uint64_t* state, double* out, int n) {
  const I offsets = Offsets(1, 1);
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    Ops::Store(out + i, Neg(LogV(UniformV(Words(*state, offsets)))));
    *state += kLanes * kGolden;
  }
  if (i < n) {
    const int left = n - i;
    Ops::StoreFirst(out + i, Neg(LogV(UniformV(Words(*state, offsets)))), left);
    *state += static_cast<std::uint64_t>(left) * kGolden;
  }
}

// Many streams of one step: kLanes streams per vector, one lane each, so a stream's few draws do
// not leave lanes empty; pair j of every stream is one vector operation.
void ManyNormals(const std::uint64_t* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride) {
  if (n < 4 || len > 64) {  // few streams or long ones: vectorise within each stream instead
    for (int e = 0; e < n; ++e) {
      std::uint64_t state = Mix64(keys[e] ^ step);
      double spare = 0.0;
      bool has_spare = false;
      StreamNormals(&state, out + e * stride, len, &spare, &has_spare);
    }
    return;
  }
  const int pairs = (len + 1) / 2;
  double buf[2 * kLanes];
  for (int e0 = 0; e0 < n; e0 += kLanes) {
    const int lanes = n - e0 < kLanes ? n - e0 : kLanes;
    const I states = StreamStates(keys + e0, step, lanes);
    double* base = out + e0 * stride;
    for (int j = 0; j < pairs; ++j) {
      D z0, z1;
      BoxMullerV(WordsAt(states, 2 * static_cast<std::uint64_t>(j) + 1), WordsAt(states, 2 * static_cast<std::uint64_t>(j) + 2), &z0, &z1);
      Ops::Store(buf, z0);
      Ops::Store(buf + kLanes, z1);
      for (int l = 0; l < lanes; ++l) base[l * stride + 2 * j] = buf[l];
      if (2 * j + 1 < len)
        for (int l = 0; l < lanes; ++l) base[l * stride + 2 * j + 1] = buf[kLanes + l];
    }
  }
}

void ManyExponentials(const std::uint64_t* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride) {
  if (n < 4 || len > 64) {
    for (int e = 0; e < n; ++e) {
      std::uint64_t state = Mix64(keys[e] ^ step);
      StreamExponentials(&state, out + e * stride, len);
    }
    return;
  }
  constexpr int kBlock = 16;  // draws per stream computed before they are stored
  double buf[kBlock * kLanes];
  for (int e0 = 0; e0 < n; e0 += kLanes) {
    const int lanes = n - e0 < kLanes ? n - e0 : kLanes;
    const I states = StreamStates(keys + e0, step, lanes);
    double* base = out + e0 * stride;
    for (int j0 = 0; j0 < len; j0 += kBlock) {
      const int cnt = len - j0 < kBlock ? len - j0 : kBlock;
      // Independent vector blocks first (they overlap in the out-of-order window), then the
      // transposed stores.
      for (int j = 0; j < cnt; ++j)
        Ops::Store(buf + kLanes * j, Neg(LogV(UniformV(WordsAt(states, static_cast<std::uint64_t>(j0 + j) + 1)))));
      for (int l = 0; l < lanes; ++l)
        for (int j = 0; j < cnt; ++j) base[l * stride + j0 + j] = buf[kLanes * j + l];
    }
  }
}

void Logs(const double* u, double* out, int n) {
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) Ops::Store(out + i, LogV(Ops::LoadD(u + i)));
  if (i < n) Ops::StoreFirst(out + i, LogV(Ops::LoadFirstD(u + i, n - i)), n - i);
}

void UnitCircle(const std::uint64_t* b, double* c, double* s, int n) {
  int i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    D cv, sv;
    UnitCircleV(Ops::Load(b + i), &cv, &sv);
    Ops::Store(c + i, cv);
    Ops::Store(s + i, sv);
  }
  if (i < n) {
    D cv, sv;
    UnitCircleV(Ops::LoadFirst(b + i, n - i), &cv, &sv);
    Ops::StoreFirst(c + i, cv, n - i);
    Ops::StoreFirst(s + i, sv, n - i);
  }
}

void NextWords(std::uint64_t state, std::uint64_t* out, int n) {
  const I offsets = Offsets(1, 1);
  int i = 0;
  for (; i + kLanes <= n; i += kLanes, state += kLanes * kGolden) Ops::StoreI(out + i, Words(state, offsets));
  if (i < n) {
    std::uint64_t buf[kLanes];
    Ops::StoreI(buf, Words(state, offsets));
    std::memcpy(out + i, buf, sizeof(std::uint64_t) * (n - i));
  }
}

}  // namespace wcs::random::kernels::WCS_SIMD_NS
