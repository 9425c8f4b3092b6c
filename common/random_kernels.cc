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

// K independent vectors of a target as one: every operation is applied to each in turn, so the
// compiler interleaves K dependency chains. The draws are latency-bound (a word's hash, logarithm,
// square root and polynomials are one chain of about 80 cycles): a single chain leaves most of
// the core idle, and two or four side by side overlap. Each lane's operations are unchanged.
#define WCS_ALWAYS_INLINE inline __attribute__((always_inline))

template <class B, int K>
struct Multi {
  struct I { typename B::I v[K]; };
  struct D { typename B::D v[K]; };
  static constexpr int kLanes = K * B::kLanes;
  template <class F> WCS_ALWAYS_INLINE static I MapI(F f) { I r; for (int k = 0; k < K; ++k) r.v[k] = f(k); return r; }
  template <class F> WCS_ALWAYS_INLINE static D MapD(F f) { D r; for (int k = 0; k < K; ++k) r.v[k] = f(k); return r; }
  WCS_ALWAYS_INLINE static I Set1(std::uint64_t x) { return MapI([&](int) { return B::Set1(x); }); }
  WCS_ALWAYS_INLINE static I Add(I a, I b) { return MapI([&](int k) { return B::Add(a.v[k], b.v[k]); }); }
  WCS_ALWAYS_INLINE static I Sub(I a, I b) { return MapI([&](int k) { return B::Sub(a.v[k], b.v[k]); }); }
  WCS_ALWAYS_INLINE static I Xor(I a, I b) { return MapI([&](int k) { return B::Xor(a.v[k], b.v[k]); }); }
  WCS_ALWAYS_INLINE static I And(I a, I b) { return MapI([&](int k) { return B::And(a.v[k], b.v[k]); }); }
  WCS_ALWAYS_INLINE static I Or(I a, I b) { return MapI([&](int k) { return B::Or(a.v[k], b.v[k]); }); }
  template <int S> WCS_ALWAYS_INLINE static I Srl(I a) { return MapI([&](int k) { return B::template Srl<S>(a.v[k]); }); }
  template <int S> WCS_ALWAYS_INLINE static I Sll(I a) { return MapI([&](int k) { return B::template Sll<S>(a.v[k]); }); }
  WCS_ALWAYS_INLINE static I MulLo(I a, I b) { return MapI([&](int k) { return B::MulLo(a.v[k], b.v[k]); }); }
  WCS_ALWAYS_INLINE static D U53ToDouble(I a) { return MapD([&](int k) { return B::U53ToDouble(a.v[k]); }); }
  WCS_ALWAYS_INLINE static D SmallToDouble(I a) { return MapD([&](int k) { return B::SmallToDouble(a.v[k]); }); }
  WCS_ALWAYS_INLINE static D AsDouble(I a) { return MapD([&](int k) { return B::AsDouble(a.v[k]); }); }
  WCS_ALWAYS_INLINE static I AsInt(D a) { return MapI([&](int k) { return B::AsInt(a.v[k]); }); }
  WCS_ALWAYS_INLINE static D C(double c) { return MapD([&](int) { return B::C(c); }); }
  WCS_ALWAYS_INLINE static D Add(D a, D b) { return MapD([&](int k) { return B::Add(a.v[k], b.v[k]); }); }
  WCS_ALWAYS_INLINE static D Sub(D a, D b) { return MapD([&](int k) { return B::Sub(a.v[k], b.v[k]); }); }
  WCS_ALWAYS_INLINE static D Mul(D a, D b) { return MapD([&](int k) { return B::Mul(a.v[k], b.v[k]); }); }
  WCS_ALWAYS_INLINE static D Div(D a, D b) { return MapD([&](int k) { return B::Div(a.v[k], b.v[k]); }); }
  WCS_ALWAYS_INLINE static D Sqrt(D a) { return MapD([&](int k) { return B::Sqrt(a.v[k]); }); }
  WCS_ALWAYS_INLINE static D Fma(D a, D b, D c) { return MapD([&](int k) { return B::Fma(a.v[k], b.v[k], c.v[k]); }); }
  WCS_ALWAYS_INLINE static D SelectEq(I q, std::uint64_t v, D a, D b) { return MapD([&](int k) { return B::SelectEq(q.v[k], v, a.v[k], b.v[k]); }); }
};

template <class O> using IOf = typename O::I;
template <class O> using DOf = typename O::D;
using I = Ops::I;
using D = Ops::D;
constexpr int kLanes = Ops::kLanes;
using Ops2 = Multi<Ops, 2>;
using Ops4 = Multi<Ops, 4>;

WCS_ALWAYS_INLINE std::uint64_t Mix64(std::uint64_t z) {  // wcs::random::Mix64
  z += kGolden;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The SplitMix64 finaliser of the lanes' counters (RandomStream::NextU64 without the increment).
template <class O = Ops>
WCS_ALWAYS_INLINE IOf<O> Finalise(IOf<O> z) {
  z = O::MulLo(O::Xor(z, O::template Srl<30>(z)), O::Set1(0xbf58476d1ce4e5b9ULL));
  z = O::MulLo(O::Xor(z, O::template Srl<27>(z)), O::Set1(0x94d049bb133111ebULL));
  return O::Xor(z, O::template Srl<31>(z));
}

// The words at counter state + offsets[j].
WCS_ALWAYS_INLINE I Words(std::uint64_t state, I offsets) { return Finalise(Ops::Add(Ops::Set1(state), offsets)); }


// K vectors of words: vector i at `first + i * step` increments past the counters `states`.
template <int K>
WCS_ALWAYS_INLINE IOf<Multi<Ops, K>> WordsAtK(I states, std::uint64_t first, std::uint64_t step) {
  using M = Multi<Ops, K>;
  return Finalise<M>(M::MapI([&](int i) { return Ops::Add(states, Ops::Set1((first + step * i) * kGolden)); }));
}

WCS_ALWAYS_INLINE I Offsets(std::uint64_t first, std::uint64_t step) {
  std::uint64_t o[kLanes];
  for (int j = 0; j < kLanes; ++j) o[j] = (first + step * j) * kGolden;
  return Ops::Load(o);
}

template <class O = Ops>
WCS_ALWAYS_INLINE DOf<O> Neg(DOf<O> x) { return O::AsDouble(O::Xor(O::AsInt(x), O::Set1(0x8000000000000000ULL))); }

template <class O>
WCS_ALWAYS_INLINE DOf<O> AtanhSeriesV(DOf<O> z) {
  const double* c = kAtanhSeries;
  using VD = DOf<O>;
  const VD z2 = O::Mul(z, z), z4 = O::Mul(z2, z2), z8 = O::Mul(z4, z4);
  const VD p03 = O::Fma(O::Fma(O::C(c[3]), z, O::C(c[2])), z2, O::Fma(O::C(c[1]), z, O::C(c[0])));
  const VD p47 = O::Fma(O::Fma(O::C(c[7]), z, O::C(c[6])), z2, O::Fma(O::C(c[5]), z, O::C(c[4])));
  const VD p811 = O::Fma(O::Fma(O::C(c[11]), z, O::C(c[10])), z2, O::Fma(O::C(c[9]), z, O::C(c[8])));
  return O::Fma(p811, z8, O::Fma(p47, z4, p03));
}

template <class O>
WCS_ALWAYS_INLINE DOf<O> SinSeriesV(DOf<O> z) {
  const double* c = kSinSeries;
  using VD = DOf<O>;
  const VD z2 = O::Mul(z, z), z4 = O::Mul(z2, z2);
  const VD p03 = O::Fma(O::Fma(O::C(c[3]), z, O::C(c[2])), z2, O::Fma(O::C(c[1]), z, O::C(c[0])));
  const VD p46 = O::Fma(O::C(c[6]), z2, O::Fma(O::C(c[5]), z, O::C(c[4])));
  return O::Fma(p46, z4, p03);
}

template <class O>
WCS_ALWAYS_INLINE DOf<O> CosSeriesV(DOf<O> z) {
  const double* c = kCosSeries;
  using VD = DOf<O>;
  const VD z2 = O::Mul(z, z), z4 = O::Mul(z2, z2);
  const VD p03 = O::Fma(O::Fma(O::C(c[3]), z, O::C(c[2])), z2, O::Fma(O::C(c[1]), z, O::C(c[0])));
  const VD p47 = O::Fma(O::Fma(O::C(c[7]), z, O::C(c[6])), z2, O::Fma(O::C(c[5]), z, O::C(c[4])));
  return O::Fma(p47, z4, p03);
}

template <class O = Ops>
WCS_ALWAYS_INLINE DOf<O> UniformV(IOf<O> w) {
  return O::Mul(O::Add(O::U53ToDouble(O::template Srl<11>(w)), O::C(0.5)), O::C(0x1.0p-53));
}

template <class O = Ops>
WCS_ALWAYS_INLINE DOf<O> LogV(DOf<O> u) {
  using VI = IOf<O>;
  using VD = DOf<O>;
  const VI bits = O::AsInt(u);
  const VI top = O::And(O::template Srl<51>(bits), O::Set1(1));
  const VI exponent = O::Add(O::Sub(O::And(O::template Srl<52>(bits), O::Set1(0x7ff)), O::Set1(1023)), top);
  const VI mbits = O::Or(O::And(bits, O::Set1(0x000fffffffffffffULL)), O::template Sll<52>(O::Sub(O::Set1(1023), top)));
  const VD m = O::AsDouble(mbits);
  const VD e = O::SmallToDouble(exponent);
  const VD f = O::Sub(m, O::C(1.0));
  const VD s = O::Div(f, O::Add(O::C(2.0), f));
  const VD z = O::Mul(s, s);
  const VD t = O::Mul(z, AtanhSeriesV<O>(z));
  const VD log1p = O::Mul(O::C(2.0), O::Fma(s, t, s));
  return O::Fma(e, O::C(kLn2Hi), O::Fma(e, O::C(kLn2Lo), log1p));
}

// cos and sin of the angle 2 pi (b >> 11) / 2^53, as detail::BoxMuller forms them.
template <class O = Ops>
WCS_ALWAYS_INLINE void UnitCircleV(IOf<O> b, DOf<O>* cos_out, DOf<O>* sin_out) {
  using VI = IOf<O>;
  using VD = DOf<O>;
  const VI k = O::template Srl<11>(b);
  const VI n = O::template Srl<51>(O::Add(k, O::Set1(std::uint64_t{1} << 50)));
  const VD phi = O::Mul(O::SmallToDouble(O::Sub(k, O::template Sll<51>(n))), O::C(kQuarterTurnPerUnit));
  const VD z = O::Mul(phi, phi);
  const VD sn = O::Fma(O::Mul(phi, z), SinSeriesV<O>(z), phi);
  const VD cs = O::Fma(z, CosSeriesV<O>(z), O::C(1.0));
  const VI q = O::And(n, O::Set1(3));
  VD c = cs, s = sn;
  c = O::SelectEq(q, 1, Neg<O>(sn), c);
  c = O::SelectEq(q, 2, Neg<O>(cs), c);
  c = O::SelectEq(q, 3, sn, c);
  s = O::SelectEq(q, 1, cs, s);
  s = O::SelectEq(q, 2, Neg<O>(sn), s);
  s = O::SelectEq(q, 3, Neg<O>(cs), s);
  *cos_out = c;
  *sin_out = s;
}

// The lanes' Box-Muller pairs (detail::BoxMuller lane by lane): z0 = r cos, z1 = r sin.
template <class O = Ops>
WCS_ALWAYS_INLINE void BoxMullerV(IOf<O> a, IOf<O> b, DOf<O>* z0, DOf<O>* z1) {
  const DOf<O> r = O::Sqrt(O::Mul(O::C(-2.0), LogV<O>(UniformV<O>(a))));
  DOf<O> c, s;
  UnitCircleV<O>(b, &c, &s);
  *z0 = O::Mul(r, c);
  *z1 = O::Mul(r, s);
}

// -log of the lanes' uniforms: exponential draws.
template <class O = Ops>
WCS_ALWAYS_INLINE DOf<O> ExponentialV(IOf<O> w) { return Neg<O>(LogV<O>(UniformV<O>(w))); }

// Counters of kLanes fresh streams RandomStream(keys[e], step), lanes past `lanes` zero.
WCS_ALWAYS_INLINE I StreamStates(const std::uint64_t* keys, std::uint64_t step, int lanes) {
  const I x = Ops::Xor(Ops::LoadFirst(keys, lanes), Ops::Set1(step));
  return Finalise(Ops::Add(x, Ops::Set1(kGolden)));  // Mix64
}

}  // namespace

// Independent vectors in flight (Multi): 4 measured fastest on Zen 3 (AVX2), 1.2-1.45x the
// single chain's draws per second (bench/wcs_benchmarks BM_Normals, BM_Exponentials).
constexpr int kChains = 4;

void StreamNormals(std::uint64_t* state, double* out, int n, double* spare, bool* has_spare) {
  constexpr int kBlock = 2 * kLanes;  // draws per vector pair
  // Pair j of a block takes words 2j + 1 and 2j + 2 past the counter.
  const I odd = Offsets(1, 2), even = Offsets(2, 2);
  int i = 0;
  // kChains blocks side by side while they fill (block c at state + c kBlock increments).
  for (; i + kChains * kBlock <= n; i += kChains * kBlock) {
    using M = Multi<Ops, kChains>;
    const auto at = [&](I offsets) {
      return Finalise<M>(M::MapI([&](int c) { return Ops::Add(Ops::Set1(*state + c * kBlock * kGolden), offsets); }));
    };
    DOf<M> z0, z1;
    BoxMullerV<M>(at(odd), at(even), &z0, &z1);
    for (int c = 0; c < kChains; ++c) {
      D lo, hi;
      Ops::Interleave(z0.v[c], z1.v[c], &lo, &hi);
      Ops::Store(out + i + c * kBlock, lo);
      Ops::Store(out + i + c * kBlock + kLanes, hi);
    }
    *state += kChains * kBlock * kGolden;
  }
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
  for (; i + kChains * kLanes <= n; i += kChains * kLanes) {  // kChains vectors side by side
    using M = Multi<Ops, kChains>;
    const DOf<M> x = ExponentialV<M>(
        Finalise<M>(M::MapI([&](int c) { return Ops::Add(Ops::Set1(*state + c * kLanes * kGolden), offsets); })));
    for (int c = 0; c < kChains; ++c) Ops::Store(out + i + c * kLanes, x.v[c]);
    *state += kChains * kLanes * kGolden;
  }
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

// Pairs j .. j + K - 1 of kLanes streams with counters `states` into buf: pair j + i's first
// draws at buf[2 kLanes i], its second at buf[2 kLanes i + kLanes].
template <int K>
WCS_ALWAYS_INLINE void NormalPairs(I states, int j, double* buf) {
  using M = Multi<Ops, K>;
  DOf<M> z0, z1;
  const auto first = 2 * static_cast<std::uint64_t>(j);
  BoxMullerV<M>(WordsAtK<K>(states, first + 1, 2), WordsAtK<K>(states, first + 2, 2), &z0, &z1);
  for (int i = 0; i < K; ++i) {
    Ops::Store(buf + 2 * kLanes * i, z0.v[i]);
    Ops::Store(buf + 2 * kLanes * i + kLanes, z1.v[i]);
  }
}

// Draws j .. j + K - 1 (words j + 1 ...) of kLanes streams into buf, draw j + i at buf[kLanes i].
template <int K>
WCS_ALWAYS_INLINE void ExponentialDraws(I states, int j, double* buf) {
  using M = Multi<Ops, K>;
  const DOf<M> x = ExponentialV<M>(WordsAtK<K>(states, static_cast<std::uint64_t>(j) + 1, 1));
  for (int i = 0; i < K; ++i) Ops::Store(buf + kLanes * i, x.v[i]);
}


// Many streams of one step: kLanes streams per vector, one lane each, so a stream's few draws do
// not leave lanes empty; kChains pairs (or draws) of every stream are computed side by side.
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
  double buf[2 * kLanes * kChains];
  for (int e0 = 0; e0 < n; e0 += kLanes) {
    const int lanes = n - e0 < kLanes ? n - e0 : kLanes;
    const I states = StreamStates(keys + e0, step, lanes);
    double* base = out + e0 * stride;
    for (int j = 0; j < pairs;) {
      const int left = pairs - j;
      const int k = left >= kChains ? kChains : left >= 2 ? 2 : 1;
      if (k == kChains) NormalPairs<kChains>(states, j, buf);
      else if (k == 2) NormalPairs<2>(states, j, buf);
      else NormalPairs<1>(states, j, buf);
      for (int i = 0; i < k; ++i, ++j) {
        const double* bi = buf + 2 * kLanes * i;
        for (int l = 0; l < lanes; ++l) base[l * stride + 2 * j] = bi[l];
        if (2 * j + 1 < len)
          for (int l = 0; l < lanes; ++l) base[l * stride + 2 * j + 1] = bi[kLanes + l];
      }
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
  static_assert(kBlock % kChains == 0, "a block is whole chains");
  double buf[kBlock * kLanes];
  for (int e0 = 0; e0 < n; e0 += kLanes) {
    const int lanes = n - e0 < kLanes ? n - e0 : kLanes;
    const I states = StreamStates(keys + e0, step, lanes);
    double* base = out + e0 * stride;
    for (int j0 = 0; j0 < len; j0 += kBlock) {
      const int cnt = len - j0 < kBlock ? len - j0 : kBlock;
      // The block's vectors first, then the transposed stores.
      int j = 0;
      for (; j + kChains <= cnt; j += kChains) ExponentialDraws<kChains>(states, j0 + j, buf + kLanes * j);
      for (; j + 2 <= cnt; j += 2) ExponentialDraws<2>(states, j0 + j, buf + kLanes * j);
      for (; j < cnt; ++j) ExponentialDraws<1>(states, j0 + j, buf + kLanes * j);
      for (int l = 0; l < lanes; ++l)
        for (int jj = 0; jj < cnt; ++jj) base[l * stride + j0 + jj] = buf[kLanes * jj + l];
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
