#pragma once
// The batched water-filling of MyopicOptimalPolicy::WaterFillColumns, one namespace per target
// (policy/water_fill_kernels.cc is compiled once per target: -march=x86-64-v4 for avx512,
// -march=x86-64-v3 for avx2). myopic_optimal.cc chooses among them with wcs::simd::Active().

#include <cstddef>

namespace wcs::policy::water_fill {

/// The most plants a kernel handles (columns of more plants go to the per-column WaterFill).
constexpr int kMaxPlants = 32;

/// Water-fills columns 0..n-1 of the m x n blocks h (column stride ldh) and D (ldd) into p
/// (ldp), m <= kMaxPlants, episodes side by side in the vector lanes. Each column's result is
/// MyopicOptimalPolicy::WaterFill's to the bit, except for the columns where the closed form
/// meets a non-finite intermediate: their indices go to redo[0..returned count) and their p is
/// left unspecified (the caller runs WaterFill on them, which takes its bisection fallback).
#define WCS_WATER_FILL_DECLARE_TARGET(ns)                                                                   \
  namespace ns {                                                                                           \
  int WaterFillColumns(const double* h, std::ptrdiff_t ldh, const double* D, std::ptrdiff_t ldd, int m, int n, \
                       double p_max, double* p, std::ptrdiff_t ldp, int* redo);                            \
  }
WCS_WATER_FILL_DECLARE_TARGET(avx512)
WCS_WATER_FILL_DECLARE_TARGET(avx2)
#undef WCS_WATER_FILL_DECLARE_TARGET

}  // namespace wcs::policy::water_fill
