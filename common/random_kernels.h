#pragma once
// The vector kernels of the random draws (common/random.cc), one namespace per target:
// common/random_kernels.cc is compiled once per target (-march=x86-64-v4 for avx512,
// -march=x86-64-v3 for avx2, both with -ffp-contract=off). random.cc chooses among them with
// wcs::simd::Active(). Every lane performs detail::BoxMuller's and detail::Log's IEEE operations
// in their order, so each target returns the scalar path's numbers to the bit.

#include <cstddef>
#include <cstdint>

namespace wcs::random::kernels {

#define WCS_RANDOM_DECLARE_TARGET(ns)                                                                      \
  namespace ns {                                                                                           \
  /* n normals of the stream with counter *state (no spare pending); an odd n leaves the pair's */        \
  /* second draw in *spare and sets *has_spare. */                                                         \
  void StreamNormals(std::uint64_t* state, double* out, int n, double* spare, bool* has_spare);           \
  void StreamExponentials(std::uint64_t* state, double* out, int n);                                      \
  /* RandomStream(keys[e], step).Normals(out + e * stride, len) for e < n (keys: EpisodeKey values). */   \
  void ManyNormals(const std::uint64_t* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride); \
  void ManyExponentials(const std::uint64_t* keys, std::uint64_t step, int n, int len, double* out,       \
                        std::ptrdiff_t stride);                                                            \
  /* The generator's pieces alone, for the library comparison (bench/library_benchmarks.cc) and */       \
  /* their tests: out[i] = detail::Log(u[i]); (c, s)[i] = the cosine and sine BoxMuller takes from */      \
  /* word b[i]; out[i] = the i-th NextU64() of a stream whose counter is state. */                        \
  void Logs(const double* u, double* out, int n);                                                         \
  void UnitCircle(const std::uint64_t* b, double* c, double* s, int n);                                   \
  void NextWords(std::uint64_t state, std::uint64_t* out, int n);                                         \
  }
WCS_RANDOM_DECLARE_TARGET(avx512)
WCS_RANDOM_DECLARE_TARGET(avx2)
#undef WCS_RANDOM_DECLARE_TARGET

}  // namespace wcs::random::kernels
