#pragma once
// The library side of the comparison in bench/library_benchmarks.cc: SLEEF's vector logarithm and
// sin/cos, and Random123's Philox4x32-10, over arrays, one namespace per target
// (bench/library_kernels.cc is compiled per target; SLEEF declares its AVX-512 functions only
// when the file is compiled for AVX-512).

#include <cstdint>

namespace wcs::bench::library {

#define WCS_LIBRARY_DECLARE_TARGET(ns)                                                      \
  namespace ns {                                                                            \
  /* out[i] = ln u[i], SLEEF's 1.0-ulp (u10) or 3.5-ulp (u35) variant. */                   \
  void SleefLogs(const double* u, double* out, int n, bool u10);                            \
  /* (c, s)[i] = cos, sin of 2 pi (b[i] >> 11) / 2^53 by Sleef_sincospi (3.5 ulp). */       \
  void SleefUnitCircle(const std::uint64_t* b, double* c, double* s, int n);                \
  /* out[0..n) = 64-bit words of Philox4x32-10 (two per counter), key `key`, counters from */ \
  /* `first` up. */                                                                          \
  void PhiloxWords(std::uint64_t key, std::uint64_t first, std::uint64_t* out, int n);      \
  }
WCS_LIBRARY_DECLARE_TARGET(avx512)
WCS_LIBRARY_DECLARE_TARGET(avx2)
#undef WCS_LIBRARY_DECLARE_TARGET

}  // namespace wcs::bench::library
