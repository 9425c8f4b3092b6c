// The batched water-filling of MyopicOptimalPolicy::WaterFillColumns. This file is compiled once
// per target (CMake wcs_simd_kernels: WCS_SIMD_NS is the target's namespace, the -march its
// instruction set) and must not use out-of-line library templates (std::min, containers).
//
// Episodes sit side by side in the lanes of a vector (8 on avx512, 4 on avx2; GCC vector
// extensions, so one source serves both widths). Each lane performs exactly WaterFill's IEEE
// operations in WaterFill's order, so each column's result is WaterFill's to the bit:
//   - L_i = ln(h_i D_i) by the same libm call (std::log, one value at a time: a vector log would
//     round differently in the last bits);
//   - each candidate's place in the decreasing order is counted as WaterFill counts it (the number
//     of larger candidates, ties by index); the candidates are then scattered into that order;
//   - the running sums s, r and the level, the powers and their sum run in that order, a lane
//     frozen (by selects) where WaterFill's loop stops; the loop ends when every lane has stopped.
// No operation here can contract to a fused multiply-add (compiled with -ffp-contract=off anyway).

#include <immintrin.h>

#include <cmath>
#include <cstddef>

#include "policy/water_fill_targets.h"

#ifndef WCS_SIMD_NS
#error "policy/water_fill_kernels.cc is compiled per target by wcs_simd_kernels (CMakeLists.txt)"
#endif

namespace wcs::policy::water_fill::WCS_SIMD_NS {

namespace {

#if defined(__AVX512F__)
constexpr int kLanes = 8;
#else
constexpr int kLanes = 4;
#endif
typedef double VD __attribute__((vector_size(8 * kLanes)));
typedef decltype(VD{} > VD{}) VI;  // the type of a comparison: 64-bit lanes, all ones or zeros

template <typename To, typename From>
inline To Bits(From f) {
  static_assert(sizeof(To) == sizeof(From), "same size");
  To t;
  __builtin_memcpy(&t, &f, sizeof t);
  return t;
}

inline VD Splat(double x) {
  VD v;
  for (int l = 0; l < kLanes; ++l) v[l] = x;
  return v;
}
inline VI SplatI(long x) {
  VI v;
  for (int l = 0; l < kLanes; ++l) v[l] = x;
  return v;
}
inline VD Load(const double* p) {
  VD v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void Store(double* p, VD v) { __builtin_memcpy(p, &v, sizeof v); }
inline void StoreI(long* p, VI v) { __builtin_memcpy(p, &v, sizeof v); }
// c ? a : b lane by lane (c's lanes are all ones or all zeros).
inline VD Select(VI c, VD a, VD b) { return Bits<VD>((Bits<VI>(a) & c) | (Bits<VI>(b) & ~c)); }
inline VI SelectI(VI c, VI a, VI b) { return (a & c) | (b & ~c); }
// All ones where x is finite (x - x is 0 exactly then, NaN for infinities and NaN).
inline VI Finite(VD x) { return (x - x) == Splat(0.0); }
inline bool Any(VI v) {
#if defined(__AVX512F__)
  return _mm512_test_epi64_mask(Bits<__m512i>(v), Bits<__m512i>(v)) != 0;
#else
  return !_mm256_testz_si256(Bits<__m256i>(v), Bits<__m256i>(v));
#endif
}

}  // namespace

int WaterFillColumns(const double* h, std::ptrdiff_t ldh, const double* D, std::ptrdiff_t ldd, int m, int n,
                     double p_max, double* p, std::ptrdiff_t ldp, int* redo) {
  // Lane-major copies: row i of a block holds plant i of the block's kLanes episodes.
  alignas(64) double hm[kMaxPlants][kLanes], dm[kMaxPlants][kLanes], lm[kMaxPlants][kLanes];
  // The candidates in decreasing order of L (entries at and beyond a lane's count are stale).
  alignas(64) double ls[kMaxPlants][kLanes] = {}, hs[kMaxPlants][kLanes] = {};
  alignas(64) long rm[kMaxPlants][kLanes];
  alignas(64) double pm_out[kMaxPlants][kLanes];
  VI cand[kMaxPlants], rank[kMaxPlants];
  const VD zero = Splat(0.0), one = Splat(1.0), budget = Splat(p_max), equal = Splat(p_max / m);
  int redone = 0;
  for (int e0 = 0; e0 < n; e0 += kLanes) {
    const int lanes = n - e0 < kLanes ? n - e0 : kLanes;
    for (int l = 0; l < kLanes; ++l) {
      const bool real = l < lanes;
      const double* hc = h + (e0 + l) * ldh;
      const double* dc = D + (e0 + l) * ldd;
      for (int i = 0; i < m; ++i) {
        const double hh = real ? hc[i] : 0.0, dd = real ? dc[i] : 0.0;
        hm[i][l] = hh;
        dm[i][l] = dd;
        lm[i][l] = (hh > 0 && dd > 0) ? std::log(hh * dd) : 0.0;
      }
    }
    VI k = SplatI(0);
    for (int i = 0; i < m; ++i) {
      cand[i] = (Load(hm[i]) > zero) & (Load(dm[i]) > zero);
      k -= cand[i];
    }
    // Places: the number of candidates with a larger L, or an equal L and a smaller index.
    for (int a = 0; a < m; ++a) {
      const VD la = Load(lm[a]);
      VI r = SplatI(0);
      for (int b = 0; b < m; ++b) {
        const VD lb = Load(lm[b]);
        VI before = (lb > la);
        if (b < a) before |= (lb == la);
        r -= before & cand[b];
      }
      rank[a] = r;
      StoreI(rm[a], r);
    }
    for (int a = 0; a < m; ++a)
      for (int l = 0; l < kLanes; ++l)
        if (hm[a][l] > 0 && dm[a][l] > 0) {
          ls[rm[a][l]][l] = lm[a][l];
          hs[rm[a][l]][l] = hm[a][l];
        }
    // Levels relative to the largest L, in decreasing order of L, as WaterFill: a lane stops
    // after plant j when the next candidate's L does not exceed the level.
    const VI some = (k > SplatI(0));
    const VD top = Load(ls[0]);
    VD s = zero, r = zero, level = zero;
    VI active = SplatI(0), running = some;
    for (int j = 0; j < m; ++j) {
      const VI jv = SplatI(j);
      const VI run = running & (jv < k);
      if (!Any(run)) break;
      const VD lj = Load(ls[j]), hj = Load(hs[j]);
      const VD s1 = s + (lj - top) / hj;
      const VD r1 = r + one / hj;
      const VD level1 = top + (s1 - budget) / r1;
      s = Select(run, s1, s);
      r = Select(run, r1, r);
      level = Select(run, level1, level);
      active = SelectI(run, jv + 1, active);
      running = j + 1 < m ? run & (Load(ls[j + 1]) > level) : SplatI(0);
    }
    VI bad = some & ~(Finite(level) & Finite(s) & Finite(r));
    // The powers' sum in the same order (adding +0 for the lanes that are done changes nothing).
    VD sum = zero;
    for (int j = 0; j < m; ++j) {
      const VI in = (SplatI(j) < active);
      if (!Any(in)) break;
      const VD x = (Load(ls[j]) - level) / Load(hs[j]);
      sum += Select(in & (x > zero), x, zero);
    }
    bad |= some & ~((sum > zero) & Finite(sum));
    const VD scale = budget / sum;
    for (int a = 0; a < m; ++a) {
      const VI on = cand[a] & (rank[a] < active);
      const VD x = (Load(lm[a]) - level) / Load(hm[a]);
      const VD v = Select((x > zero), x, zero) * scale;
      Store(pm_out[a], Select(some, Select(on, v, zero), equal));
    }
    for (int l = 0; l < lanes; ++l) {
      double* pc = p + (e0 + l) * ldp;
      for (int i = 0; i < m; ++i) pc[i] = pm_out[i][l];
      if (bad[l]) redo[redone++] = e0 + l;
    }
  }
  return redone;
}

}  // namespace wcs::policy::water_fill::WCS_SIMD_NS
