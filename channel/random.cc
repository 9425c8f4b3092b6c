#include "channel/random.h"

// The batched draws are the scalar calls in a loop. An AVX-512 version (eight SplitMix64 words
// per vector, the ziggurat's first try with two table gathers, scalar completion of the lanes
// that fail it) was measured and not kept: on the reference Zen 5 VM a 512-bit gather costs
// about two cycles per element, so the lookups alone took as long as the whole scalar draw
// (2.2-3.0 against 2.4-2.5 ns per draw for 8-16 draws per stream; docs/performance.md).

namespace wcs::channel {

void RandomStream::Normals(double* out, int n) {
  for (int k = 0; k < n; ++k) out[k] = Normal();
}

void RandomStream::Exponentials(double* out, int n) {
  for (int k = 0; k < n; ++k) out[k] = Exponential();
}

void Normals(const EpisodeKey* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride) {
  for (int e = 0; e < n; ++e) RandomStream(keys[e], step).Normals(out + e * stride, len);
}

void Exponentials(const EpisodeKey* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride) {
  for (int e = 0; e < n; ++e) RandomStream(keys[e], step).Exponentials(out + e * stride, len);
}

}  // namespace wcs::channel
